"""The pipeline that plans a task file end to end (DESIGN.md §2; paper §3.1–3.2).

:func:`~posplan.pipeline.plan_task.plan_task` is the whole flow in one short function: the
task's rules compiled, its goal checked (:mod:`~posplan.pipeline.task_goal`), the world and
the body built, the goal reduced by the planner with the discrete search as its constraint
solver, and the key postures placed; :mod:`~posplan.pipeline.plan_document` writes the
result as ``plan.json``.

May import every stage below it: errors, dsl, compiler, engine, planner, body, world,
solvers, motion. Only the cli imports the pipeline.
"""
