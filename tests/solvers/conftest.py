"""Fixtures of the solvers' tests: the spatial relations, ``position-of`` among them."""

from __future__ import annotations

import importlib

import pytest

from posplan.plugins import plugins


@pytest.fixture(scope="module")
def rel():
    """The world's relations module, with every relation a plan of a scene queries registered
    (:func:`posplan.solvers.placing_relations.register_placing_relations`), and the registry
    back as it was afterwards, so that other tests see no stray plug-ins.
    """
    placing = importlib.import_module("posplan.solvers.placing_relations")
    placing.register_placing_relations()
    yield importlib.import_module("posplan.world.relations")
    plugins.reset()
