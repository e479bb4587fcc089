"""Fixtures of the world's tests: the spatial relations, registered for a test module."""

from __future__ import annotations

import importlib

import pytest

from posplan.plugins import plugins


@pytest.fixture(scope="module")
def rel():
    """The world's relations module, with every relation a plan of a scene queries registered
    (``position-of`` too, the solvers' relation that searches: the planner's tests here ask
    it through the rules), and the registry back as it was afterwards, so that other tests
    see no stray plug-ins.
    """
    placing = importlib.import_module("posplan.solvers.placing_relations")
    placing.register_placing_relations()
    yield importlib.import_module("posplan.world.relations")
    plugins.reset()
