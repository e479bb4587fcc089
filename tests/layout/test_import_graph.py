"""The house's layering (DESIGN.md §2–3): data moves one way through posplan's stages.

The import graph of ``posplan/`` is read from the source (every ``import``, at module level
or inside a function, under ``TYPE_CHECKING`` or not: each is an arrow a reader follows), and
checked against :data:`ALLOWED`, the one list of arrows between the package's parts, and for
cycles between files.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "posplan"

#: The ground: modules every layer may import (the version and lazy API, the error root,
#: reading a user's files, plug-in specs and their registry, the shipped JSON Schemas).
GROUND = {"posplan", "errors", "input_files", "plugins", "schemas"}

#: Each part of posplan and the parts it may import, from the ground up (DESIGN.md §3). A
#: part is a subpackage or a module at the package's root; the ground is listed above.
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "input_files": {"errors"},
    "plugins": {"errors"},
    "schemas": set(),
    "posplan": set(),
    "stdlib_rules": set(),
    "demo": set(),
    "dsl": {"errors", "input_files"},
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


#: Parts that may reach into another part only through the modules named: the solvers see
#: the planner through its constraint-solver protocol and the world it hands them.
ONLY_THROUGH: dict[tuple[str, str], set[str]] = {
    ("solvers", "planner"): {"posplan.planner.solver", "posplan.planner.simulated_world"},
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imported(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The posplan modules that the module ``name`` imports, each by its dotted name."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            targets = [
                f"{origin}.{alias.name}" if f"{origin}.{alias.name}" in known else origin
                for alias in node.names
            ]
        else:
            continue
        for target in targets:
            while target not in known and "." in target:
                target = target.rpartition(".")[0]
            if target in known and target != name:
                found.add(target)
    return found


def import_graph() -> nx.DiGraph:
    known = modules()
    graph = nx.DiGraph()
    graph.add_nodes_from(known)
    for name, path in known.items():
        graph.add_edges_from((name, target) for target in imported(name, path, known))
    return graph


def part_of(module: str) -> str:
    pieces = module.split(".")
    return pieces[1] if len(pieces) > 1 else "posplan"


def test_every_part_of_the_package_has_a_place_in_the_layering():
    parts = {part_of(m) for m in modules()}
    assert parts <= set(ALLOWED), f"parts with no row in ALLOWED: {sorted(parts - set(ALLOWED))}"


def test_no_import_runs_outside_the_allowed_arrows():
    wrong = []
    for source, target in import_graph().edges:
        a, b = part_of(source), part_of(target)
        if a == b:
            continue
        if b not in ALLOWED[a] and b not in GROUND - {a}:
            wrong.append(f"{source} -> {target} ({a} may not import {b})")
        elif (a, b) in ONLY_THROUGH and target not in ONLY_THROUGH[a, b]:
            wrong.append(f"{source} -> {target} ({a} sees {b} only through its protocol)")
    # the ground's own order: errors under everything, nothing under errors
    for source, target in import_graph().edges:
        a, b = part_of(source), part_of(target)
        if a in GROUND and b in GROUND and a != b and b not in ALLOWED[a]:
            wrong.append(f"{source} -> {target} ({a} may not import {b})")
    assert not wrong, "imports against the layering:\n" + "\n".join(sorted(set(wrong)))


def test_no_file_imports_another_that_imports_it_back():
    cycles = [sorted(c) for c in nx.strongly_connected_components(import_graph()) if len(c) > 1]
    assert not cycles, "import cycles between files:\n" + "\n".join(map(str, cycles))


def test_the_graph_reader_sees_imports_inside_functions_and_relative_ones(tmp_path):
    # the checks above are only as good as the reader: it must not miss a lazy import
    known = {f"posplan.{name}": tmp_path / f"{name}.py" for name in "abc"}
    source = "def f():\n    from posplan import b\n    from . import c\n"
    (tmp_path / "a.py").write_text(source)
    assert imported("posplan.a", tmp_path / "a.py", known) == {"posplan.b", "posplan.c"}


SUBPACKAGES = sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))


def test_the_subpackages_are_the_parts_the_layering_names():
    assert set(SUBPACKAGES) <= set(ALLOWED)
    assert {"dsl", "compiler", "engine", "planner", "body", "world", "solvers"} <= set(SUBPACKAGES)


@pytest.mark.parametrize("part", SUBPACKAGES)
def test_every_subpackage_says_what_it_is_for_and_what_it_may_import(part):
    init = PACKAGE / part / "__init__.py"
    doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or ""
    assert "May import" in doc, f"{init}: the docstring does not say what it may import"
