"""Constraint solvers (paper §3.2): the plug-in interface, the registry and the backends.

The compiler already knows the constraints by name through :mod:`posplan.plugins`; the
backends that satisfy them are registered here.
"""
