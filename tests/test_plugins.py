"""The plug-in registry: Python-implemented relations known to the compiler (paper §2.3)."""

from __future__ import annotations

import pytest

from posplan.compiler import check_rules
from posplan.plugins import DuplicatePluginError, PluginSpec, Registry, plugins, register_plugin


@pytest.fixture(autouse=True)
def clean_registry(monkeypatch):
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")
    plugins.reset()
    yield
    plugins.reset()


RULES = """
no prelude.
ok(X) :- ?graspable-by(X, right_hand).
"""


def test_unregistered_relation_is_an_unknown_predicate():
    result = check_rules(texts=[("r.rules", RULES)])
    assert result.program is None
    (error,) = result.errors
    assert error.code == "unknown-predicate"
    assert "graspable-by/2" in error.message
    assert (error.line, error.column) == (3, 10)  # at the `?` of the query


def test_registered_relation_is_known_without_a_declaration():
    register_plugin(
        PluginSpec("relation", "graspable-by", (("Object", "object"), ("Hand", "part")))
    )
    result = check_rules(texts=[("r.rules", RULES)])
    assert result.errors == ()
    program = result.program
    assert program.signatures["graspable-by/2"].params[1].type == "part"
    assert [lit.kind for lit in program.clauses[0].body] == ["query"]


def test_registered_constraint_classifies_as_constraint():
    register_plugin(PluginSpec("constraint", "clear-of", (("Part", "part"),)))
    text = "no prelude.\ng(A) :- clear-of(A)."
    program = check_rules(texts=[("r.rules", text)]).program
    assert program.clauses[0].body[0].kind == "constraint"


def test_duplicate_plugin_is_rejected():
    register_plugin(PluginSpec("relation", "near", (("A", None), ("B", None))))
    with pytest.raises(DuplicatePluginError, match="`near/2` is already registered"):
        register_plugin(PluginSpec("relation", "near", (("X", None), ("Y", None))))


def test_unknown_kind_is_rejected():
    with pytest.raises(ValueError, match="plug-in kind"):
        register_plugin(PluginSpec("oracle", "x", ()))


def test_reset_keeps_builtins_only():
    reg: Registry[str] = Registry("posplan.test-nothing")
    reg.register("kept", "a", builtin=True)
    reg.register("dropped", "b")
    assert list(reg) == ["dropped", "kept"]
    reg.reset()
    assert list(reg) == ["kept"]
    assert reg.get("dropped") is None


class _EntryPoint:
    def __init__(self, name, value):
        self.name = name
        self._value = value

    def load(self):
        if isinstance(self._value, Exception):
            raise self._value
        return self._value


def test_entry_points_are_discovered_lazily_and_broken_ones_remembered(monkeypatch):
    spec = PluginSpec("relation", "from-ep", (("A", None),))
    calls = []

    def fake_entry_points(group):
        calls.append(group)
        return [_EntryPoint("good", [spec]), _EntryPoint("bad", ImportError("no module x"))]

    monkeypatch.setattr("posplan.plugins.entry_points", fake_entry_points)
    reg: Registry[PluginSpec] = Registry("posplan.plugins-test")
    assert calls == []  # nothing is loaded before the first look-up
    assert reg.get("from-ep/1") is spec
    assert calls == ["posplan.plugins-test"]
    assert "ImportError: no module x" in reg.broken["bad"]
    reg.get("from-ep/1")
    assert calls == ["posplan.plugins-test"]  # discovered once
