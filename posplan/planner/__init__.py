"""The goal-reduction planner (paper §3.1, Table 6) and the Horn engine it queries.

:mod:`~posplan.planner.engine` runs the pure Horn part of a compiled program, compiled into
specialised Python; :mod:`~posplan.planner.plan` is the paper's ``Plan`` procedure over the
planning rules, with a simple temporal network (:mod:`~posplan.planner.temporal`) for orderings,
a simulated world (:mod:`~posplan.planner.world`) for queries and conditions, and
constraint solvers (:mod:`~posplan.planner.solver`) for the goals no rule reduces.
"""
