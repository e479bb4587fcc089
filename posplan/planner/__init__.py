"""The goal-reduction planner: the paper's ``Plan`` procedure (paper §3.1, Table 6).

:mod:`~posplan.planner.plan` reduces the task's goals over the planning rules, asking the
Horn engine (:mod:`posplan.engine`) its queries, with a simple temporal network
(:mod:`~posplan.planner.temporal`) for orderings, a simulated world
(:mod:`~posplan.planner.simulated_world`) for queries and conditions, and constraint solvers
behind one protocol (:mod:`~posplan.planner.solver`) for the goals no rule reduces.

May import: ``posplan.engine``, ``posplan.compiler``, ``posplan.dsl``, ``posplan.errors``,
``posplan.plugins``. Never the body, the world or the solvers: they plug in through
:class:`~posplan.planner.solver.ConstraintSolver`.
"""
