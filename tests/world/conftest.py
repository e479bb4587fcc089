"""Fixtures of the world's tests: the spatial relations, registered for a test module."""

from __future__ import annotations

import importlib

import pytest

from posplan.plugins import plugins


@pytest.fixture(scope="module")
def rel():
    """The relations, registered for these tests (importing them registers them), and the
    registry back as it was afterwards, so that other tests see no stray plug-ins.
    """
    module = importlib.import_module("posplan.world.relations")
    module.register_world_relations()
    yield module
    plugins.reset()
