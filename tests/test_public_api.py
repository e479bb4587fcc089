"""The public API of posplan/__init__.py: every name resolves on first use, and the compiled
program travels through JSON and Prolog text by those names alone (DESIGN.md §5)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import posplan


@pytest.mark.parametrize("name", sorted(set(posplan.__all__) - {"__version__"}))
def test_every_public_name_resolves(name):
    assert callable(getattr(posplan, name)) or isinstance(getattr(posplan, name), type)


def test_a_program_read_back_from_its_json_answers_as_the_original():
    text = "parent(tom, bob).\nparent(bob, liz).\n"
    text += "ancestor(X, Y) :- parent(X, Y).\nancestor(X, Y) :- parent(X, Z), ancestor(Z, Y).\n"
    program = posplan.compile_text(text, "family.rules")
    data = json.loads(json.dumps(posplan.program_to_json(program)))
    again = posplan.program_from_json(data)
    assert posplan.program_to_json(again) == posplan.program_to_json(program)
    exported = "ancestor(X,Y) :-\n    parent(X,Z),\n    ancestor(Z,Y)."
    assert exported in posplan.program_to_prolog(again)


def test_importing_posplan_imports_none_of_its_stages():
    code = "import sys, posplan; print(sorted(m for m in sys.modules if m.startswith('posplan.')))"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]"
