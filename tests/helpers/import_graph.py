"""Reading a package's import graph from its source, for tests/layout (DESIGN.md §3).

Every arrow a reader of the code would follow counts: ``import`` and ``from ... import`` at
module level, inside functions and under ``TYPE_CHECKING``, relative or absolute;
``import_module("pkg.mod")`` with a literal name; a name taken from the package's root that
the root's lazy table (``_LAZY``) maps to a module; and the ``__init__`` of every package a
module outside it imports into (importing ``a.b.c`` runs ``a/b/__init__.py``). The root's
``__version__`` is a constant, not a stage: importing it is no arrow.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx


def module_name(root: Path, path: Path) -> str:
    """The dotted name of the module at ``path`` in the package whose folder is ``root``."""
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules(root: Path) -> dict[str, Path]:
    return {module_name(root, p): p for p in sorted(root.rglob("*.py"))}


def lazy_names(root: Path) -> dict[str, str]:
    """The root's lazy public names, each with the module it is imported from on first use."""
    tree = ast.parse((root / "__init__.py").read_text(encoding="utf-8"))
    for node in tree.body:
        target = node.target if isinstance(node, ast.AnnAssign) else None
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
        if isinstance(target, ast.Name) and target.id == "_LAZY" and node.value is not None:
            table = ast.literal_eval(node.value)
            return {name: module for name, (module, _attr) in table.items()}
    return {}


def imported(name: str, path: Path, known: dict[str, Path], lazy: dict[str, str]) -> set[str]:
    """The modules of ``known`` that the module ``name`` (at ``path``) imports."""
    root = next(iter(known)).split(".")[0]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: list[str] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            for alias in node.names:
                if origin == root and alias.name == "__version__":
                    continue
                if origin == root and alias.name in lazy:
                    targets.append(lazy[alias.name])
                elif f"{origin}.{alias.name}" in known:
                    targets.append(f"{origin}.{alias.name}")
                else:
                    targets.append(origin)
        elif _is_import_module_call(node):
            targets.append(node.args[0].value)
    if name == root:
        targets += lazy.values()
    found: set[str] = set()
    for target in targets:
        while target not in known and "." in target:
            target = target.rpartition(".")[0]
        if target not in known or target == name:
            continue
        found.add(target)
        # the packages the import runs the __init__ of, from outside them
        pieces = target.split(".")
        for n in range(2, len(pieces)):
            enclosing = ".".join(pieces[:n])
            if enclosing in known and not f"{name}.".startswith(f"{enclosing}."):
                found.add(enclosing)
    found.discard(name)
    return found


def _is_import_module_call(node: ast.AST) -> bool:
    if not (isinstance(node, ast.Call) and node.args):
        return False
    func = node.func
    called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    first = node.args[0]
    return (
        called == "import_module"
        and isinstance(first, ast.Constant)
        and isinstance(first.value, str)
    )


def import_graph(root: Path) -> nx.DiGraph:
    """Every module of the package at ``root`` and the arrows of its imports."""
    known = modules(root)
    lazy = lazy_names(root)
    graph = nx.DiGraph()
    graph.add_nodes_from(known)
    for name, path in known.items():
        graph.add_edges_from((name, target) for target in imported(name, path, known, lazy))
    return graph


def part_of(module: str) -> str:
    """The part of the package a module belongs to: its subpackage, or its own name at the
    root (``posplan.errors`` is ``errors``; the root itself is ``posplan``).
    """
    pieces = module.split(".")
    return pieces[1] if len(pieces) > 1 else pieces[0]


def arrows_against(
    graph: nx.DiGraph,
    allowed: dict[str, set[str]],
    ground: set[str],
    only_through: dict[tuple[str, str], set[str]],
) -> list[str]:
    """Each import between parts that ``allowed`` does not list, as a readable line."""
    wrong = []
    for source, target in graph.edges:
        a, b = part_of(source), part_of(target)
        if a == b:
            continue
        may = allowed.get(a, set()) | (ground - {a} if a not in ground else set())
        if b not in may:
            wrong.append(f"{source} -> {target} ({a} may not import {b})")
        elif (a, b) in only_through and target not in only_through[a, b]:
            wrong.append(f"{source} -> {target} ({a} sees {b} only through its protocol)")
    return sorted(set(wrong))


def cycles(graph: nx.DiGraph) -> list[list[str]]:
    """The groups of files that import one another, round and back."""
    return sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1)
