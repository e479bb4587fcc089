"""Reading the fields of a compiled program's JSON (DESIGN.md §5): plain values and terms.

DESIGN.md §5 offers the compiled JSON to other planners, so a program file is untrusted
input: the Horn engine generates Python from its clauses, and a variable slot or a clause
id that is anything but a small integer would end up in that code. :class:`FieldReader`
checks each value for its type and range as it is read and names the field's path in the
one error it raises: ``prog.json: clauses[3].head.args[0]: a variable slot must be an
integer from 0 to 4, not "x"``. :mod:`posplan.compiler.program_schema` reads a whole program
with it.

The limits keep a crafted file from exhausting memory or the C stack; each is well above
anything the compiler writes (it refuses terms nested more than about 500 deep itself).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any, NoReturn

from posplan.compiler.program import Origin
from posplan.compiler.terms import Str, Struct, Term, Var, make_list
from posplan.errors import PosplanError

MAX_CLAUSES = 2_000_000
MAX_ARITY = 1024
MAX_SLOTS = 100_000
MAX_TERM_DEPTH = 1000
MAX_TERM_NODES = 5_000_000
#: Lines and columns of an origin; beyond any file posplan reads.
MAX_POSITION = 1 << 40


class ProgramFormatError(PosplanError):
    """A JSON document that is not a compiled posplan program; the message names the file
    and the field.
    """


def shown(value: Any) -> str:
    """A value as a message shows it: JSON, escaped to ASCII (no control characters reach
    the terminal), cut short.
    """
    try:
        text = json.dumps(value, ensure_ascii=True)
    except (TypeError, ValueError):
        text = type(value).__name__
    return text if len(text) <= 60 else text[:57] + "..."


def json_type(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    names = {dict: "an object", list: "an array", str: "a string", int: "an integer"}
    for kind, name in names.items():
        if isinstance(value, kind):
            return name
    return "a number" if isinstance(value, float) else type(value).__name__


class FieldReader:
    """Builds a Program from JSON-like data, checking each field; ``source`` names the file
    in messages.
    """

    def __init__(self, source: str) -> None:
        self.source = source
        self.nodes = 0

    def fail(self, at: str, message: str) -> NoReturn:
        where = f"{self.source}: {at}" if at else self.source
        raise ProgramFormatError(f"{where}: {message}")

    # --- plain values -------------------------------------------------------------------

    def record(self, value: Any, at: str, keys: tuple[str, ...]) -> Mapping[str, Any]:
        """An object with exactly ``keys``."""
        if not isinstance(value, Mapping):
            self.fail(at, f"must be an object with keys {', '.join(keys)}, not {shown(value)}")
        for key in keys:
            if key not in value:
                self.fail(at, f"missing key {shown(key)}")
        for key in value:
            if key not in keys:
                self.fail(at, f"unknown key {shown(key)} (expected {', '.join(keys)})")
        return value

    def items(self, value: Any, at: str, limit: int = MAX_CLAUSES) -> list[Any]:
        if not isinstance(value, list):
            self.fail(at, f"must be an array, not {json_type(value)}")
        if len(value) > limit:
            self.fail(at, f"has {len(value):,} items; posplan reads at most {limit:,}")
        return value

    def mapping(self, value: Any, at: str) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            self.fail(at, f"must be an object, not {json_type(value)}")
        if len(value) > MAX_CLAUSES:
            self.fail(at, f"has {len(value):,} entries; posplan reads at most {MAX_CLAUSES:,}")
        for key in value:
            self.text(key, at, "a key")
        return value

    def text(self, value: Any, at: str, what: str = "a string") -> str:
        if not isinstance(value, str):
            self.fail(at, f"{what} must be a string, not {shown(value)}")
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            self.fail(at, f"{what} must be Unicode text, not a lone surrogate ({shown(value)})")
        return value

    def optional_text(self, value: Any, at: str, what: str = "a name") -> str | None:
        return None if value is None else self.text(value, at, what)

    def integer(self, value: Any, at: str, low: int, high: int, what: str) -> int:
        if type(value) is not int or not low <= value <= high:
            self.fail(at, f"{what} must be an integer from {low} to {high}, not {shown(value)}")
        return value

    def number(self, value: Any, at: str, what: str) -> float:
        try:
            # float() of an integer past 1.8e308 overflows: that is no finite number either.
            finite = type(value) in (int, float) and math.isfinite(float(value))
        except OverflowError:
            finite = False
        if not finite:
            self.fail(at, f"{what} must be a finite number, not {shown(value)}")
        return value

    def boolean(self, value: Any, at: str, what: str) -> bool:
        if type(value) is not bool:
            self.fail(at, f"{what} must be true or false, not {shown(value)}")
        return value

    def choice(self, value: Any, at: str, choices: tuple[str, ...], what: str) -> str:
        if not isinstance(value, str) or value not in choices:
            self.fail(at, f"{what} must be one of {', '.join(choices)}, not {shown(value)}")
        return value

    def names(self, value: Any, at: str) -> tuple[str, ...]:
        return tuple(self.text(v, f"{at}[{i}]") for i, v in enumerate(self.items(value, at)))

    def slot_names(self, value: Any, at: str) -> tuple[str, ...]:
        return tuple(
            self.text(v, f"{at}[{i}]") for i, v in enumerate(self.items(value, at, MAX_SLOTS))
        )

    def origin(self, value: Any, at: str) -> Origin:
        items = self.items(value, at, 3)
        if len(items) != 3:
            self.fail(at, f"an origin is [file, line, column], not {shown(value)}")
        return Origin(
            self.text(items[0], f"{at}[0]", "a file name"),
            self.integer(items[1], f"{at}[1]", 0, MAX_POSITION, "a line"),
            self.integer(items[2], f"{at}[2]", 0, MAX_POSITION, "a column"),
        )

    # --- terms --------------------------------------------------------------------------

    def term(self, value: Any, at: str, nslots: int, depth: int = 0) -> Term:
        """A term whose variables are slots below ``nslots``."""
        self.nodes += 1
        if self.nodes > MAX_TERM_NODES:
            self.fail(at, f"the program has more than {MAX_TERM_NODES:,} term nodes")
        if depth > MAX_TERM_DEPTH:
            self.fail(at, f"terms nest more than {MAX_TERM_DEPTH} deep")
        if isinstance(value, str):
            return self.text(value, at, "an atom")
        if type(value) is int:
            return value
        if type(value) is float:
            return self.number(value, at, "a number")
        if not isinstance(value, Mapping):
            self.fail(at, f"not a term: {shown(value)}")
        if "var" in value:
            self.record(value, at, ("var",))
            if nslots == 0:
                self.fail(f"{at}.var", f"no variables are declared here, not {shown(value['var'])}")
            return Var(self.integer(value["var"], f"{at}.var", 0, nslots - 1, "a variable slot"))
        if "str" in value:
            self.record(value, at, ("str",))
            return Str(self.text(value["str"], f"{at}.str"))
        if "list" in value:
            self.record(value, at, ("list", "tail"))
            raw = self.items(value["list"], f"{at}.list", MAX_TERM_NODES)
            if not raw:
                self.fail(f"{at}.list", 'an empty list is the atom "[]"')
            items = [self.term(v, f"{at}.list[{i}]", nslots, depth + 1) for i, v in enumerate(raw)]
            return make_list(items, self.term(value["tail"], f"{at}.tail", nslots, depth + 1))
        if "f" in value:
            self.record(value, at, ("f", "args"))
            name = self.text(value["f"], f"{at}.f", "a functor")
            raw = self.items(value["args"], f"{at}.args", MAX_ARITY)
            if not raw:
                self.fail(f"{at}.args", "a compound term has at least one argument")
            args = tuple(
                self.term(v, f"{at}.args[{i}]", nslots, depth + 1) for i, v in enumerate(raw)
            )
            return Struct(name, args)
        self.fail(at, f"not a term: {shown(value)} (expected var, str, list or f)")

    def callable_term(self, value: Any, at: str, nslots: int) -> Term:
        term = self.term(value, at, nslots)
        if not isinstance(term, (str, Struct)):
            self.fail(at, f"must be an atom or a compound term, not {shown(value)}")
        return term

    def meta(self, value: Any, at: str, nslots: int) -> tuple[tuple[str, Term], ...]:
        out = []
        for i, pair in enumerate(self.items(value, at)):
            here = f"{at}[{i}]"
            if not isinstance(pair, list) or len(pair) != 2:
                self.fail(here, f"a property is [key, value], not {shown(pair)}")
            out.append(
                (
                    self.text(pair[0], f"{here}[0]", "a key"),
                    self.term(pair[1], f"{here}[1]", nslots),
                )
            )
        return tuple(out)
