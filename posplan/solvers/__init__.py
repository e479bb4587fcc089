"""Constraint solvers (paper §3.2): the plug-in interface, the registry and the backends.

The compiler already knows the constraints by name through :mod:`posplan.plugins`; the
backends that satisfy them are registered here, and so is ``position-of``, the spatial
relation that needs the discrete search (:mod:`posplan.solvers.placing_relations`).

May import: the planner only through its constraint-solver protocol and its simulated world,
the world, the body, the compiler and the ground (DESIGN.md §3); never the motion, the
pipeline or the command line.
"""
