"""A :class:`Program` as JSON and back, exactly (``posplan compile -o program.json``).

Terms are written so that every kind stays distinct: an atom is a JSON string, an integer or
a float a JSON number (floats always carry a fraction or exponent), a variable
``{"var": slot}``, a string ``{"str": text}``, a list ``{"list": [items...], "tail": T}``
(``T`` is ``"[]"`` for a proper list) and any other compound ``{"f": name, "args": [...]}``.
The top level carries ``"format": "posplan.program/1"``.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from posplan.compiler.program import (
    LITERAL_KINDS,
    Adjustment,
    Clause,
    Effect,
    Literal,
    Origin,
    Param,
    PredicateIndex,
    Primitive,
    Profile,
    Program,
    Signature,
    Task,
)
from posplan.compiler.terms import CONS, Str, Struct, Term, Var, list_items, make_list
from posplan.errors import PosplanError

FORMAT = "posplan.program/1"


class ProgramFormatError(PosplanError):
    """A JSON document that is not a compiled posplan program."""


def term_to_json(t: Term) -> Any:
    if isinstance(t, Struct):
        if t.name == CONS and len(t.args) == 2:
            # A list is written flat, so a long list is not a deeply nested document.
            items, tail = list_items(t)
            return {"list": [term_to_json(i) for i in items], "tail": term_to_json(tail)}
        return {"f": t.name, "args": [term_to_json(a) for a in t.args]}
    if isinstance(t, Var):
        return {"var": t.slot}
    if isinstance(t, Str):
        return {"str": t.value}
    return t


def term_from_json(d: Any) -> Term:
    if isinstance(d, dict):
        if "f" in d:
            return Struct(d["f"], tuple(term_from_json(a) for a in d["args"]))
        if "list" in d:
            items = [term_from_json(i) for i in d["list"]]
            if not items:
                raise ProgramFormatError(f"not a term: {d!r}")
            return make_list(items, term_from_json(d["tail"]))
        if "var" in d:
            return Var(d["var"])
        if "str" in d:
            return Str(d["str"])
        raise ProgramFormatError(f"not a term: {d!r}")
    if isinstance(d, bool) or d is None or isinstance(d, list):
        raise ProgramFormatError(f"not a term: {d!r}")
    return d


def _origin(o: Origin) -> list[Any]:
    return [o.path, o.line, o.column]


def _meta(pairs: tuple[tuple[str, Term], ...]) -> list[Any]:
    return [[k, term_to_json(v)] for k, v in pairs]


def _meta_back(items: list[Any]) -> tuple[tuple[str, Term], ...]:
    return tuple((k, term_from_json(v)) for k, v in items)


def _literal(lit: Literal) -> dict[str, Any]:
    return {"kind": lit.kind, "term": term_to_json(lit.term), "negated": lit.negated,
            "origin": _origin(lit.origin)}  # fmt: skip


def _literal_back(d: dict[str, Any]) -> Literal:
    if d["kind"] not in LITERAL_KINDS:
        raise ProgramFormatError(
            f"unknown literal kind {d['kind']!r} (expected one of {', '.join(LITERAL_KINDS)})"
        )
    return Literal(d["kind"], term_from_json(d["term"]), d["negated"], Origin(*d["origin"]))


def _clause(c: Clause) -> dict[str, Any]:
    return {
        "id": c.id, "key": c.key, "name": c.name, "style": c.style,
        "head": term_to_json(c.head), "body": [_literal(b) for b in c.body],
        "var_names": list(c.var_names), "comfort": c.comfort, "tags": list(c.tags),
        "meta": _meta(c.meta), "origin": _origin(c.origin), "pure": c.pure,
    }  # fmt: skip


def _clause_back(d: dict[str, Any]) -> Clause:
    return Clause(
        id=d["id"], key=d["key"], head=term_from_json(d["head"]),
        body=tuple(_literal_back(b) for b in d["body"]), var_names=tuple(d["var_names"]),
        style=d["style"], name=d["name"], comfort=d["comfort"], tags=tuple(d["tags"]),
        meta=_meta_back(d["meta"]), origin=Origin(*d["origin"]), pure=d["pure"],
    )  # fmt: skip


def program_to_json(p: Program) -> dict[str, Any]:
    """The whole program as JSON-able data."""
    return {
        "format": FORMAT,
        "sources": [list(s) for s in p.sources],
        "profile_names": list(p.profile_names),
        "clauses": [_clause(c) for c in p.clauses],
        "deductions": [_clause(c) for c in p.deductions],
        "index": {
            k: {
                "clauses": list(v.clauses),
                "var_first": list(v.var_first),
                "by_first": {f: list(ids) for f, ids in v.by_first.items()},
            }
            for k, v in p.index.items()
        },  # fmt: skip
        "primitives": {
            k: {
                "name": v.name,
                "pattern": term_to_json(v.pattern),
                "var_names": list(v.var_names),
                "properties": _meta(v.properties),
                "effects": [
                    {
                        "kind": e.kind,
                        "fluent": term_to_json(e.fluent),
                        "conditions": [_literal(c) for c in e.conditions],
                    }
                    for e in v.effects
                ],
                "origin": _origin(v.origin),
            }
            for k, v in p.primitives.items()
        },  # fmt: skip
        "signatures": {
            k: {
                "kind": s.kind,
                "name": s.name,
                "params": [[q.name, q.type, q.mode] for q in s.params],
                "meta": _meta(s.meta),
                "origin": _origin(s.origin),
            }
            for k, s in p.signatures.items()
        },  # fmt: skip
        "parts": {k: _meta(v) for k, v in p.parts.items()},
        "profiles": {
            k: {
                "name": v.name,
                "meta": _meta(v.meta),
                "origin": _origin(v.origin),
                "adjustments": [[a.target, a.op, a.amount] for a in v.adjustments],
            }
            for k, v in p.profiles.items()
        },  # fmt: skip
        "tasks": {
            k: {
                "name": t.name,
                "pattern": term_to_json(t.pattern),
                "body": [_literal(b) for b in t.body],
                "var_names": list(t.var_names),
                "meta": _meta(t.meta),
                "origin": _origin(t.origin),
            }
            for k, t in p.tasks.items()
        },  # fmt: skip
        "dynamic": sorted(p.dynamic),
    }


def program_from_json(d: Mapping[str, Any]) -> Program:
    """Read back what :func:`program_to_json` wrote; anything else is a
    :class:`ProgramFormatError`.
    """
    if not isinstance(d, Mapping) or d.get("format") != FORMAT:
        raise ProgramFormatError(f"not a compiled posplan program (expected format {FORMAT})")
    try:
        return _program_from_json(d)
    except (KeyError, TypeError, ValueError) as exc:
        raise ProgramFormatError(f"malformed compiled program: {exc!r}") from exc


def _program_from_json(d: Mapping[str, Any]) -> Program:
    index = {
        k: PredicateIndex(tuple(v["clauses"]),
                          MappingProxyType({f: tuple(i) for f, i in v["by_first"].items()}),
                          tuple(v["var_first"]))
        for k, v in d["index"].items()
    }  # fmt: skip
    primitives = {
        k: Primitive(v["name"], term_from_json(v["pattern"]), tuple(v["var_names"]),
                     _meta_back(v["properties"]),
                     tuple(Effect(e["kind"], term_from_json(e["fluent"]),
                                  tuple(_literal_back(c) for c in e["conditions"]))
                           for e in v["effects"]),
                     Origin(*v["origin"]))
        for k, v in d["primitives"].items()
    }  # fmt: skip
    signatures = {
        k: Signature(s["kind"], s["name"], tuple(Param(*q) for q in s["params"]),
                     _meta_back(s["meta"]), Origin(*s["origin"]))
        for k, s in d["signatures"].items()
    }  # fmt: skip
    profiles = {
        k: Profile(v["name"], tuple(Adjustment(*a) for a in v["adjustments"]),
                   _meta_back(v["meta"]), Origin(*v["origin"]))
        for k, v in d["profiles"].items()
    }  # fmt: skip
    tasks = {
        k: Task(t["name"], term_from_json(t["pattern"]),
                tuple(_literal_back(b) for b in t["body"]), tuple(t["var_names"]),
                _meta_back(t["meta"]), Origin(*t["origin"]))
        for k, t in d["tasks"].items()
    }  # fmt: skip
    return Program(
        clauses=tuple(_clause_back(c) for c in d["clauses"]),
        deductions=tuple(_clause_back(c) for c in d["deductions"]),
        primitives=MappingProxyType(primitives),
        signatures=MappingProxyType(signatures),
        parts=MappingProxyType({k: _meta_back(v) for k, v in d["parts"].items()}),
        profiles=MappingProxyType(profiles),
        tasks=MappingProxyType(tasks),
        dynamic=frozenset(d["dynamic"]),
        sources=tuple(tuple(s) for s in d["sources"]),
        profile_names=tuple(d["profile_names"]),
        index=MappingProxyType(index),
    )
