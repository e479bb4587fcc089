"""The house's layering (DESIGN.md §2–3): data moves one way through posplan's stages.

The import graph of ``posplan/`` is read from the source (``helpers/import_graph.py``: every
import, inside functions and under ``TYPE_CHECKING`` too, literal ``import_module`` calls,
the root's lazy names, the ``__init__`` an import runs) and checked against
:data:`ALLOWED`, the one list of arrows between the package's parts, and for cycles between
files. The reader and the checks are first tested on small packages made for the purpose.
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import pytest
from helpers.import_graph import arrows_against, cycles, import_graph, modules, part_of

PACKAGE = Path(__file__).resolve().parents[2] / "posplan"

#: The ground: modules every layer may import (the error root, reading a user's files,
#: plug-in specs and their registry, the shipped JSON Schemas).
GROUND = {"errors", "input_files", "plugins", "schemas"}

#: Each part of posplan and the parts it may import besides the ground, from the ground up
#: (DESIGN.md §3). A part is a subpackage or a module at the package's root.
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "input_files": {"errors"},
    "plugins": {"errors"},
    "schemas": set(),
    "stdlib_rules": set(),
    "demo": set(),
    "dsl": set(),
    "compiler": {"dsl"},
    "engine": {"compiler", "dsl"},
    "planner": {"engine", "compiler", "dsl"},
    "body": set(),
    "world": {"body", "compiler", "dsl"},
    "solvers": {"planner", "body", "world", "compiler", "dsl"},
    "motion": {"planner", "solvers", "world", "body", "engine", "compiler", "dsl"},
}
#: The pipeline may import every stage; the command line, the pipeline and every stage.
ALLOWED["pipeline"] = {"motion"} | ALLOWED["motion"]
ALLOWED["cli"] = {"pipeline"} | ALLOWED["pipeline"]
#: The root is the public API: its names are imported lazily from every stage.
ALLOWED["posplan"] = {"cli"} | ALLOWED["cli"]

#: Parts that may reach into another part only through the modules named: the solvers see
#: the planner through its constraint-solver protocol and the simulated world it hands them
#: (and the planner's ``__init__``, which importing either runs).
ONLY_THROUGH: dict[tuple[str, str], set[str]] = {
    ("solvers", "planner"): {
        "posplan.planner",
        "posplan.planner.solver",
        "posplan.planner.simulated_world",
    },
}

SUBPACKAGES = sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))


def test_every_part_of_the_package_has_a_place_in_the_layering():
    parts = {part_of(m) for m in modules(PACKAGE)}
    assert parts <= set(ALLOWED), f"parts with no row in ALLOWED: {sorted(parts - set(ALLOWED))}"


def test_no_import_runs_outside_the_allowed_arrows():
    wrong = arrows_against(import_graph(PACKAGE), ALLOWED, GROUND, ONLY_THROUGH)
    assert not wrong, "imports against the layering:\n" + "\n".join(wrong)


def test_no_file_imports_another_that_imports_it_back():
    found = cycles(import_graph(PACKAGE))
    assert not found, "import cycles between files:\n" + "\n".join(map(str, found))


def test_the_subpackages_are_the_parts_the_layering_names():
    assert set(SUBPACKAGES) <= set(ALLOWED)
    assert {"dsl", "compiler", "engine", "planner", "body", "world", "solvers"} <= set(SUBPACKAGES)


@pytest.mark.parametrize("part", SUBPACKAGES)
def test_every_subpackage_says_what_it_is_for_and_what_it_may_import(part):
    init = PACKAGE / part / "__init__.py"
    doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or ""
    assert "May import" in doc, f"{init}: the docstring does not say what it may import"


# --- the reader and the checks, on packages made for the purpose ---------------------------

TOY_ALLOWED = {"low": set(), "high": {"low"}, "pkg": {"low", "high"}}


def toy_package(folder: Path, files: dict[str, str]) -> Path:
    """A package ``pkg`` in ``folder`` with the given files (paths relative to it)."""
    root = folder / "pkg"
    files = {"__init__.py": "", "low/__init__.py": "", "high/__init__.py": "", **files}
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(textwrap.dedent(text), encoding="utf-8")
    return root


def toy_arrows(root: Path) -> list[str]:
    return arrows_against(import_graph(root), TOY_ALLOWED, set(), {})


@pytest.mark.parametrize(
    "upward",
    [
        "from pkg.high import top\n",
        "def later():\n    from pkg.high.top import thing\n",
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.high import top\n",
        "from ..high import top\n",
        "import pkg.high.top as top\n",
        "from importlib import import_module\ntop = import_module('pkg.high.top')\n",
        "from pkg import lazy_thing\n",
    ],
)
def test_an_import_up_the_layers_is_seen_however_it_is_written(tmp_path, upward):
    root = toy_package(
        tmp_path,
        {
            "__init__.py": "_LAZY = {'lazy_thing': ('pkg.high.top', 'thing')}\n",
            "high/top.py": "thing = 1\n",
            "low/base.py": upward,
        },
    )
    wrong = toy_arrows(root)
    assert any(line.startswith("pkg.low.base -> pkg.high") for line in wrong), wrong


def test_the_arrows_the_table_allows_pass(tmp_path):
    root = toy_package(
        tmp_path,
        {
            "low/base.py": "from pkg import __version__\n",
            "high/top.py": "from pkg.low import base\nfrom . import other\n",
            "high/other.py": "",
        },
    )
    assert toy_arrows(root) == []
    assert cycles(import_graph(root)) == []


def test_a_cycle_of_three_files_is_found_even_through_lazy_imports(tmp_path):
    root = toy_package(
        tmp_path,
        {
            "low/a.py": "from pkg.low import b\n",
            "low/b.py": "def f():\n    from pkg.low import c\n",
            "low/c.py": "import typing\nif typing.TYPE_CHECKING:\n    from . import a\n",
        },
    )
    assert cycles(import_graph(root)) == [["pkg.low.a", "pkg.low.b", "pkg.low.c"]]


def test_an_import_runs_the_init_of_the_package_it_goes_into(tmp_path):
    # pkg.high.top imports pkg.low.base, which runs pkg/low/__init__.py: that imports back
    root = toy_package(
        tmp_path,
        {
            "low/__init__.py": "from pkg.high import top\n",
            "low/base.py": "",
            "high/top.py": "from pkg.low import base\n",
        },
    )
    assert ["pkg.high.top", "pkg.low"] in cycles(import_graph(root))
