"""Reading a compiled program's JSON (DESIGN.md §5) into a :class:`Program`, every field
checked while the Program is built.

A program file is untrusted input (the engine generates Python from its clauses), so the
program is *parsed*, not validated and then used as it stands: :class:`ProgramReader` builds
each part from values :class:`~posplan.compiler.json_fields.FieldReader` has checked (types,
ranges, variable slots below their clause's count, the known kinds), and
:mod:`posplan.compiler.program_links` then checks what the fields say about each other
(clause ids, keys, the index, the names literals call).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from posplan.compiler.json_fields import (
    MAX_ARITY,
    MAX_CLAUSES,
    FieldReader,
    ProgramFormatError,
    shown,
)
from posplan.compiler.program import (
    LITERAL_KINDS,
    Adjustment,
    Clause,
    Effect,
    Literal,
    Param,
    PredicateIndex,
    Primitive,
    Profile,
    Program,
    Signature,
    Task,
)

FORMAT = "posplan.program/1"

CLAUSE_STYLES = ("fact", "prolog", "paper", "rule", "auxiliary", "deduction")
SIGNATURE_KINDS = ("relation", "constraint", "function")
PARAM_MODES = ("in", "out", "any")
EFFECT_KINDS = ("initiates", "terminates")
ADJUSTMENT_OPS = ("+", "-", "=")


class ProgramReader(FieldReader):
    """Builds a Program from JSON-like data; ``source`` names the file in messages."""

    # --- the program's parts ------------------------------------------------------------

    def literal(self, value: Any, at: str, nslots: int) -> Literal:
        d = self.record(value, at, ("kind", "term", "negated", "origin"))
        return Literal(
            self.choice(d["kind"], f"{at}.kind", LITERAL_KINDS, "a literal kind"),
            self.callable_term(d["term"], f"{at}.term", nslots),
            self.boolean(d["negated"], f"{at}.negated", "negated"),
            self.origin(d["origin"], f"{at}.origin"),
        )

    def literals(self, value: Any, at: str, nslots: int) -> tuple[Literal, ...]:
        return tuple(
            self.literal(v, f"{at}[{i}]", nslots) for i, v in enumerate(self.items(value, at))
        )

    def clause(self, value: Any, at: str) -> Clause:
        keys = (
            "id",
            "key",
            "name",
            "style",
            "head",
            "body",
            "var_names",
            "comfort",
            "tags",
            "meta",
            "origin",
            "pure",
        )
        d = self.record(value, at, keys)
        names = self.slot_names(d["var_names"], f"{at}.var_names")
        n = len(names)
        return Clause(
            id=self.integer(d["id"], f"{at}.id", 0, MAX_CLAUSES, "a clause id"),
            key=self.text(d["key"], f"{at}.key", "a key"),
            head=self.callable_term(d["head"], f"{at}.head", n),
            body=self.literals(d["body"], f"{at}.body", n),
            var_names=names,
            style=self.choice(d["style"], f"{at}.style", CLAUSE_STYLES, "a clause style"),
            name=self.optional_text(d["name"], f"{at}.name"),
            comfort=self.number(d["comfort"], f"{at}.comfort", "a comfort cost"),
            tags=self.names(d["tags"], f"{at}.tags"),
            meta=self.meta(d["meta"], f"{at}.meta", n),
            origin=self.origin(d["origin"], f"{at}.origin"),
            pure=self.boolean(d["pure"], f"{at}.pure", "pure"),
        )

    def clause_ids(self, value: Any, at: str, count: int) -> tuple[int, ...]:
        return tuple(
            self.integer(v, f"{at}[{i}]", 0, max(count - 1, 0), "a clause id")
            for i, v in enumerate(self.items(value, at))
        )

    def index_entry(self, value: Any, at: str, count: int) -> PredicateIndex:
        d = self.record(value, at, ("clauses", "var_first", "by_first"))
        by_first = {
            k: self.clause_ids(v, f"{at}.by_first[{shown(k)}]", count)
            for k, v in self.mapping(d["by_first"], f"{at}.by_first").items()
        }
        return PredicateIndex(
            self.clause_ids(d["clauses"], f"{at}.clauses", count),
            MappingProxyType(by_first),
            self.clause_ids(d["var_first"], f"{at}.var_first", count),
        )

    def primitive(self, value: Any, at: str) -> Primitive:
        keys = ("name", "pattern", "var_names", "properties", "effects", "origin")
        d = self.record(value, at, keys)
        names = self.slot_names(d["var_names"], f"{at}.var_names")
        n = len(names)
        effects = []
        for i, e in enumerate(self.items(d["effects"], f"{at}.effects")):
            here = f"{at}.effects[{i}]"
            e = self.record(e, here, ("kind", "fluent", "conditions"))
            effects.append(
                Effect(
                    self.choice(e["kind"], f"{here}.kind", EFFECT_KINDS, "an effect"),
                    self.callable_term(e["fluent"], f"{here}.fluent", n),
                    self.literals(e["conditions"], f"{here}.conditions", n),
                )
            )
        return Primitive(
            self.text(d["name"], f"{at}.name", "a name"),
            self.callable_term(d["pattern"], f"{at}.pattern", n),
            names,
            self.meta(d["properties"], f"{at}.properties", n),
            tuple(effects),
            self.origin(d["origin"], f"{at}.origin"),
        )

    def signature(self, value: Any, at: str) -> Signature:
        d = self.record(value, at, ("kind", "name", "params", "meta", "origin"))
        params = []
        for i, p in enumerate(self.items(d["params"], f"{at}.params", MAX_ARITY)):
            here = f"{at}.params[{i}]"
            if not isinstance(p, list) or len(p) != 3:
                self.fail(here, f"a parameter is [name, type, mode], not {shown(p)}")
            params.append(
                Param(
                    self.text(p[0], f"{here}[0]", "a parameter name"),
                    self.optional_text(p[1], f"{here}[1]", "a parameter type"),
                    self.choice(p[2], f"{here}[2]", PARAM_MODES, "a parameter mode"),
                )
            )
        return Signature(
            self.choice(d["kind"], f"{at}.kind", SIGNATURE_KINDS, "a declaration kind"),
            self.text(d["name"], f"{at}.name", "a name"),
            tuple(params),
            self.meta(d["meta"], f"{at}.meta", 0),
            self.origin(d["origin"], f"{at}.origin"),
        )

    def profile(self, value: Any, at: str) -> Profile:
        d = self.record(value, at, ("name", "meta", "origin", "adjustments"))
        adjustments = []
        for i, a in enumerate(self.items(d["adjustments"], f"{at}.adjustments")):
            here = f"{at}.adjustments[{i}]"
            if not isinstance(a, list) or len(a) != 3:
                self.fail(here, f"an adjustment is [target, op, amount], not {shown(a)}")
            adjustments.append(
                Adjustment(
                    self.text(a[0], f"{here}[0]", "a target"),
                    self.choice(a[1], f"{here}[1]", ADJUSTMENT_OPS, "an operation"),
                    self.number(a[2], f"{here}[2]", "an amount"),
                )
            )
        return Profile(
            self.text(d["name"], f"{at}.name", "a name"),
            tuple(adjustments),
            self.meta(d["meta"], f"{at}.meta", 0),
            self.origin(d["origin"], f"{at}.origin"),
        )

    def task(self, value: Any, at: str) -> Task:
        d = self.record(value, at, ("name", "pattern", "body", "var_names", "meta", "origin"))
        names = self.slot_names(d["var_names"], f"{at}.var_names")
        n = len(names)
        return Task(
            self.text(d["name"], f"{at}.name", "a name"),
            self.callable_term(d["pattern"], f"{at}.pattern", n),
            self.literals(d["body"], f"{at}.body", n),
            names,
            self.meta(d["meta"], f"{at}.meta", n),
            self.origin(d["origin"], f"{at}.origin"),
        )

    def program(self, d: Mapping[str, Any]) -> Program:
        keys = (
            "format",
            "sources",
            "profile_names",
            "clauses",
            "deductions",
            "index",
            "primitives",
            "signatures",
            "parts",
            "profiles",
            "tasks",
            "dynamic",
        )
        d = self.record(d, "", keys)
        clauses = tuple(
            self.clause(c, f"clauses[{i}]")
            for i, c in enumerate(self.items(d["clauses"], "clauses"))
        )
        deductions = tuple(
            self.clause(c, f"deductions[{i}]")
            for i, c in enumerate(self.items(d["deductions"], "deductions"))
        )
        sources = []
        for i, s in enumerate(self.items(d["sources"], "sources")):
            if not isinstance(s, list) or len(s) != 2:
                self.fail(f"sources[{i}]", f"a source is [file, digest], not {shown(s)}")
            sources.append(
                (self.text(s[0], f"sources[{i}][0]"), self.text(s[1], f"sources[{i}][1]"))
            )

        def table(name: str, read: Any) -> Mapping[str, Any]:
            entries = self.mapping(d[name], name)
            return MappingProxyType({k: read(v, f"{name}[{shown(k)}]") for k, v in entries.items()})

        return Program(
            clauses=clauses,
            deductions=deductions,
            primitives=table("primitives", self.primitive),
            signatures=table("signatures", self.signature),
            parts=table("parts", lambda v, at: self.meta(v, at, 0)),
            profiles=table("profiles", self.profile),
            tasks=table("tasks", self.task),
            dynamic=frozenset(self.names(d["dynamic"], "dynamic")),
            sources=tuple(sources),
            profile_names=self.names(d["profile_names"], "profile_names"),
            index=table("index", lambda v, at: self.index_entry(v, at, len(clauses))),
        )


def read_program(data: Any, source: str = "<program>") -> Program:
    """The Program in ``data`` (what :func:`~posplan.compiler.json_io.program_to_json`
    writes), every field checked; a :class:`ProgramFormatError` naming ``source`` and the
    field otherwise.
    """
    from posplan.compiler.program_links import check_links

    if not isinstance(data, Mapping) or data.get("format") != FORMAT:
        raise ProgramFormatError(
            f"{source}: not a compiled posplan program (expected format {FORMAT})"
        )
    reader = ProgramReader(source)
    try:
        program = reader.program(data)
    except RecursionError:
        reader.fail("", "terms nest too deeply to read")
    check_links(program, reader)
    return program
