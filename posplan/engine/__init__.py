"""The Horn engine: the pure Horn part of a compiled program, solved in Prolog's order
(paper §3.1: queries are answered, and goals reduced, by resolution).

:mod:`~posplan.engine.engine` compiles a :class:`~posplan.compiler.program.Program` into
specialised Python (:mod:`~posplan.engine.codegen`, :mod:`~posplan.engine.predicates`,
:mod:`~posplan.engine.fact_table`) over run-time terms and a trail
(:mod:`~posplan.engine.runtime`), with SWI-Prolog's arithmetic (:mod:`~posplan.engine.arith`);
:mod:`~posplan.engine.query` compiles a goal against the program's symbols.

May import: ``posplan.compiler``, ``posplan.dsl``, ``posplan.errors``, ``posplan.plugins``.
Never the planner, the world or the solvers: they sit above it.
"""
