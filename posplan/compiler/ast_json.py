"""A parsed rule file (:class:`~posplan.dsl.ast.RuleFile`) as plain JSON data and back, for
the compile cache (:mod:`posplan.compiler.cache`).

The cache folder is written by earlier runs, so what is read back is checked as strictly as
a program file: no format that can run code (no pickle), only the node kinds of
:mod:`posplan.dsl.ast`, and each field of the type that node declares. A node is written as
``[kind, field...]`` in the dataclass's field order, a span as ``[line, column, end_line,
end_column]``; anything else is a :class:`BadEntry`, which the cache treats as a miss.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

from posplan.dsl import ast


class BadEntry(ValueError):
    """Data that is not a parsed rule file as :func:`rule_file_to_json` writes it."""


_TERMS = ("Var", "Atom", "Number", "String", "Compound", "ListTerm", "PartPath", "Typed")
_LITERALS = ("Call", "Query", "Comparison", "Property")
_ITEMS = ("Clause", "Declaration", "Directive")

#: For each node kind, the type of each field but the span, in field order: ``str``,
#: ``str?`` (or null), ``number``, ``bool``, ``one:GROUP``, ``one?:GROUP`` (or null),
#: ``many:GROUP`` (an array), where GROUP names the node kinds allowed.
_GROUPS: dict[str, tuple[str, ...]] = {
    "term": _TERMS,
    "owner": ("Var", "Atom"),
    "literal": _LITERALS,
    "meta": ("MetaItem",),
    "item": _ITEMS,
}
_FIELDS: dict[str, tuple[str, ...]] = {
    "Var": ("str",),
    "Atom": ("str",),
    "Number": ("number",),
    "String": ("str",),
    "Compound": ("str", "many:term"),
    "ListTerm": ("many:term", "one?:term"),
    "PartPath": ("one:owner", "one:owner"),
    "Typed": ("one:term", "one:term"),
    "Call": ("one:term",),
    "Query": ("one:term", "bool", "bool"),
    "Comparison": ("str", "one:term", "one:term"),
    "Property": ("str", "one:term", "many:literal"),
    "MetaItem": ("str", "one:term"),
    "Clause": ("one:term", "many:literal", "str", "str?", "many:meta", "str"),
    "Declaration": ("str", "one:term", "many:meta", "many:literal", "one?:term"),
    "Directive": ("many:literal",),
    "RuleFile": ("str", "many:item"),
}
_CLASSES = {name: getattr(ast, name) for name in _FIELDS}


def rule_file_to_json(tree: ast.RuleFile) -> list[Any]:
    """``tree`` as nested JSON arrays (recursive: a tree nested past Python's limit raises
    ``RecursionError``, and the cache then does not store it).
    """
    return _node(tree)


def _node(node: Any) -> Any:
    if isinstance(node, ast.Span):
        return [node.line, node.column, node.end_line, node.end_column]
    if isinstance(node, tuple):
        return [_node(n) for n in node]
    if type(node).__name__ in _CLASSES:
        return [type(node).__name__, *(_node(getattr(node, f.name)) for f in fields(node))]
    return node  # str, int, float, bool, None


def rule_file_from_json(data: Any) -> ast.RuleFile:
    """The tree :func:`rule_file_to_json` wrote; :class:`BadEntry` for anything else."""
    tree = _read(data, ("RuleFile",))
    assert isinstance(tree, ast.RuleFile)
    return tree


def _read(data: Any, allowed: tuple[str, ...]) -> Any:
    if not isinstance(data, list) or not data or data[0] not in allowed:
        raise BadEntry(f"expected one of {', '.join(allowed)}")
    kind = data[0]
    spec = _FIELDS[kind]
    if len(data) != len(spec) + 2:
        raise BadEntry(f"a {kind} has {len(spec) + 1} fields")
    values = [_value(v, t) for v, t in zip(data[1:], spec)]
    return _CLASSES[kind](*values, span=_span(data[-1]))


def _value(value: Any, kind: str) -> Any:
    if kind == "str" or (kind == "str?" and value is not None):
        if not isinstance(value, str):
            raise BadEntry("expected a string")
        return value
    if kind == "str?":
        return None
    if kind == "number":
        # An integer of any size is a number the parser reads; only floats can be infinite.
        if type(value) not in (int, float) or (type(value) is float and not math.isfinite(value)):
            raise BadEntry("expected a finite number")
        return value
    if kind == "bool":
        if type(value) is not bool:
            raise BadEntry("expected true or false")
        return value
    how, group = kind.split(":")
    allowed = _GROUPS[group]
    if how == "many":
        if not isinstance(value, list):
            raise BadEntry("expected an array")
        return tuple(_read(v, allowed) for v in value)
    if how == "one?" and value is None:
        return None
    return _read(value, allowed)


def _span(value: Any) -> ast.Span:
    if (
        not isinstance(value, list)
        or len(value) != 4
        or not all(type(v) is int and v >= 0 for v in value)
    ):
        raise BadEntry("a span is four non-negative integers")
    return ast.Span(*value)
