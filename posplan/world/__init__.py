"""The world (DESIGN.md §9; paper Table 5, §3.2): task files, scenes of objects made of parts,
the spatial relations the rules query, collision, visibility and collision discovery.

May import: the body, the compiler's terms and their writer, the language (to check a task's
goal), and the ground (errors, input files, plug-ins). Never the Horn engine, the planner or
the solvers: the relations see the planner's world through :mod:`posplan.world.plan_world`,
and a task's solver is checked against the names its caller passes
(:func:`posplan.world.taskfile.load_task`).
"""
