"""Motion: the execution and export stage, what a plan becomes once the planner has made it
(paper §3.1: the chart of primitive motions, each with a start and an end time).

Today it holds the chart drawn as a picture (:mod:`~posplan.motion.chart`: one lane per body
part, a bar per primitive motion); the plan's motions played out over time and exported
belong here too.

May import: ``posplan.planner``, ``posplan.solvers``, ``posplan.world``, ``posplan.body``,
``posplan.engine``, ``posplan.compiler``, ``posplan.dsl`` and the ground (``posplan.errors``,
``posplan.input_files``, ``posplan.plugins``, ``posplan.schemas``). Only the pipeline and the
cli import the motion.
"""
