"""A :class:`Program` as JSON and back, exactly (``posplan compile -o program.json``).

Terms are written so that every kind stays distinct: an atom is a JSON string, an integer or
a float a JSON number (floats always carry a fraction or exponent), a variable
``{"var": slot}``, a string ``{"str": text}``, a list ``{"list": [items...], "tail": T}``
(``T`` is ``"[]"`` for a proper list) and any other compound ``{"f": name, "args": [...]}``.
The top level carries ``"format": "posplan.program/1"``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from posplan.compiler.json_fields import MAX_SLOTS, FieldReader, ProgramFormatError
from posplan.compiler.program import Clause, Literal, Origin, Program
from posplan.compiler.program_schema import FORMAT, read_program
from posplan.compiler.terms import CONS, Str, Struct, Term, Var, list_items
from posplan.input_files import read_text

__all__ = [
    "FORMAT",
    "ProgramFormatError",
    "program_from_json",
    "program_to_json",
    "read_program_file",
    "term_from_json",
    "term_to_json",
]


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
    """One term read back, checked as a program's terms are (variables at any slot)."""
    return FieldReader("<term>").term(d, "term", MAX_SLOTS)


def _origin(o: Origin) -> list[Any]:
    return [o.path, o.line, o.column]


def _meta(pairs: tuple[tuple[str, Term], ...]) -> list[Any]:
    return [[k, term_to_json(v)] for k, v in pairs]


def _literal(lit: Literal) -> dict[str, Any]:
    return {
        "kind": lit.kind,
        "term": term_to_json(lit.term),
        "negated": lit.negated,
        "origin": _origin(lit.origin),
    }


def _clause(c: Clause) -> dict[str, Any]:
    return {
        "id": c.id,
        "key": c.key,
        "name": c.name,
        "style": c.style,
        "head": term_to_json(c.head),
        "body": [_literal(b) for b in c.body],
        "var_names": list(c.var_names),
        "comfort": c.comfort,
        "tags": list(c.tags),
        "meta": _meta(c.meta),
        "origin": _origin(c.origin),
        "pure": c.pure,
    }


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
        },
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
        },
        "signatures": {
            k: {
                "kind": s.kind,
                "name": s.name,
                "params": [[q.name, q.type, q.mode] for q in s.params],
                "meta": _meta(s.meta),
                "origin": _origin(s.origin),
            }
            for k, s in p.signatures.items()
        },
        "parts": {k: _meta(v) for k, v in p.parts.items()},
        "profiles": {
            k: {
                "name": v.name,
                "meta": _meta(v.meta),
                "origin": _origin(v.origin),
                "adjustments": [[a.target, a.op, a.amount] for a in v.adjustments],
            }
            for k, v in p.profiles.items()
        },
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
        },
        "dynamic": sorted(p.dynamic),
    }


def program_from_json(d: Mapping[str, Any], source: str = "<program>") -> Program:
    """Read back what :func:`program_to_json` wrote, every field checked first
    (:mod:`posplan.compiler.program_schema`); anything else is a :class:`ProgramFormatError`
    naming ``source`` and the field.
    """
    return read_program(d, source)


def read_program_file(path: str | Path) -> Program:
    """The program in a JSON file (``posplan compile -o``), read as untrusted input: a
    regular file within the size cap (:mod:`posplan.input_files`), valid JSON nested no
    deeper than Python's parser goes, and a program whose every field checks.
    """
    text = read_text(path, "program")
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise ProgramFormatError(f"{path}:{exc.lineno}:{exc.colno}: not JSON: {exc.msg}") from None
    except RecursionError:
        raise ProgramFormatError(f"{path}: the JSON nests too deeply to read") from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise ProgramFormatError(f"{path}: {exc}") from None
    return program_from_json(data, str(path))


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number in a program (numbers are finite)")
