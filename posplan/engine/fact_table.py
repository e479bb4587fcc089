"""Predicates made of facts, kept as data (paper §3.1: goal reduction is resolution; a table
of 200,000 facts must not become 200,000 functions of generated Python).

A :class:`FactTable` holds a predicate's clauses in comfort order as *rows*. A ground fact (a
clause without a body or variables) is a tuple ``(0, arg1, ..., argN)`` of its head
arguments as run-time terms, built once and shared by every call (run-time terms are never
changed, only :class:`~posplan.engine.runtime.Ref` cells are), which the generated code
unifies with the call; a fact with variables is ``(nvars, patterns)``, its compiled head
arguments, matched by :meth:`FactTable.match` with a frame of ``nvars`` slots. A rule among
the facts is the generator function that the engine generated for that clause alone.

Calls are indexed the way SWI-Prolog's clause indexing would: by the first argument (a
dict built with the table), and, when the first argument is unbound or its rows are many, by
another bound argument (an index built on the first call that wants it). An index only
leaves out rows that cannot match, and keeps the rest in order: solutions, their order and
every binding are those of trying each clause in turn.

:meth:`FactTable.match` does exactly what the code :mod:`posplan.engine.codegen` generates
for a head does: a variable's first occurrence is the call's term itself, a structure against
an unbound variable is built with fresh variables in the same order, large structures are
built then unified. So answers, the ages of new variables (the standard order of terms) and
error frames are the same whichever way a predicate is stored.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Sequence
from typing import Any

from posplan.compiler.program import Clause
from posplan.compiler.terms import Str, Struct, Term, Var
from posplan.engine.runtime import Ref, RTerm, build

#: A table of fewer rows than this is scanned whole rather than indexed on a later argument.
INDEX_FROM = 16

#: A row: a fact ``(0, *values)`` or ``(nvars, patterns)``, or a rule's generator function.
Row = Any


def index_key(t: RTerm | Term) -> tuple[object, object] | None:
    """The index key of a bound run-time term (or of a compiled one without variables at the
    top): ``(name, arity + 1)`` for a compound, ``(type, value)`` otherwise; None for an
    unbound variable. The same key as the generated table dispatch computes.
    """
    if type(t) is Ref:
        while type(t) is Ref:
            if t.val is None:
                return None
            t = t.val
    if type(t) is tuple:
        return (t[0], len(t))
    if type(t) is Struct:
        return (t.name, len(t.args) + 1)
    if type(t) is Var:
        return None
    return (type(t), t)


def _is_big(t: Term, limit: int = 40, deepest: int = 10) -> bool:
    """The generated code's test for a head structure unified as a whole (see
    :func:`posplan.engine.codegen._is_big`, which this must agree with).
    """
    from posplan.engine.codegen import _is_big as generated_is_big

    return generated_is_big(t, limit, deepest)


class FactTable:
    """The rows of one predicate, their indexes, and the matching of a fact against a call.

    ``unify`` and ``push`` are the engine's (they record bindings on its trail).
    """

    __slots__ = (
        "arity",
        "rows",
        "by_first",
        "var_first",
        "unify",
        "push",
        "_clauses",
        "_rules",
        "_by_arg",
        "_big",
        "_heads",
    )

    def __init__(
        self,
        arity: int,
        clauses: Sequence[Clause],
        rules: dict[int, Callable[..., Any]],
        unify: Callable[[RTerm, RTerm], bool],
        push: Callable[[Ref], None],
    ) -> None:
        """``clauses`` in comfort order; ``rules`` the generated function of each clause
        with a body, by clause id. The rows and the first-argument index are made at the
        first call: a program of many tables pays only for those its goals use.
        """
        self.arity = arity
        self.unify = unify
        self.push = push
        self.rows: tuple[Row, ...] | None = None
        self.by_first: dict = {}
        self.var_first: tuple[Row, ...] = ()
        self._clauses = clauses
        self._rules = rules
        self._big: dict[int, bool] = {}  # by id of a compiled structure: built as a whole?
        self._by_arg: dict[int, tuple[dict, tuple]] = {}
        self._heads: list[tuple[Term, ...] | None] | None = None

    def _build(self) -> tuple[Row, ...]:
        # Many small acyclic tuples: the cyclic collector, triggered again and again by
        # the allocations, would scan the whole program each time for nothing.
        enabled = gc.isenabled()
        gc.disable()
        try:
            return self._make_rows()
        finally:
            if enabled:
                gc.enable()

    def _make_rows(self) -> tuple[Row, ...]:
        rows: list[Row] = []
        heads: list[tuple[Term, ...] | None] = []
        rules = self._rules
        for c in self._clauses:
            if c.body:
                rows.append(rules[c.id])
                heads.append(None)
            else:
                head = c.head.args if type(c.head) is Struct else ()  # type: ignore[union-attr]
                rows.append(fact_row(head, len(c.var_names)))
                heads.append(head)
        self.rows = tuple(rows)
        if self.arity:
            self.by_first, self.var_first = self._by_arg[0] = _index(self.rows, heads, 0)
        else:
            self.var_first = self.rows
        self._heads = heads if len(rows) >= INDEX_FROM else None
        return self.rows

    # --- choosing the rows a call can match ----------------------------------------

    def candidates(self, args: tuple[RTerm, ...]) -> tuple[Row, ...]:
        """The rows that may match a call with arguments ``args``, in order."""
        rows = self.rows
        if rows is None:
            rows = self._build()
        if not self.arity:
            return rows
        key = index_key(args[0])
        if key is not None:
            rows = self.by_first.get(key, self.var_first)
        if len(rows) < INDEX_FROM or self._heads is None:
            return rows
        for i in range(1, self.arity):  # another bound argument may narrow it down
            key = index_key(args[i])
            if key is not None:
                by, var = self._arg_index(i)
                other = by.get(key, var)
                if len(other) < len(rows):
                    rows = other
        return rows

    def _arg_index(self, i: int) -> tuple[dict, tuple]:
        found = self._by_arg.get(i)
        if found is None:
            found = self._by_arg[i] = _index(self.rows, self._heads, i)  # type: ignore[arg-type]
        return found

    # --- matching one fact --------------------------------------------------------------

    def match(self, row: tuple, args: tuple[RTerm, ...]) -> bool:
        """Unify the call's arguments with fact ``row`` (bindings on the trail)."""
        nvars = row[0]
        unify = self.unify
        if not nvars:  # the generated code matches these itself (predicates.table_source)
            for a, v in zip(args, row[1:]):
                if not unify(a, v):
                    return False
            return True
        values = row[1]
        frame: list[RTerm | None] = [None] * nvars
        for a, pat in zip(args, values):
            if not self._match(a, pat, frame):
                return False
        return True

    def _match(self, x: RTerm, pat: Term, frame: list[RTerm | None]) -> bool:
        """``x`` against head pattern ``pat``, as the generated head code does it."""
        if type(pat) is Var:
            seen = frame[pat.slot]
            if seen is None:
                frame[pat.slot] = x  # the first occurrence is the call's own term
                return True
            return self.unify(seen, x)
        while type(x) is Ref and x.val is not None:
            x = x.val
        if type(pat) is Struct:
            big = self._big.get(id(pat))
            if big is None:
                big = self._big[id(pat)] = _is_big(pat)
            if big:
                return self.unify(x, build(pat, frame))
            if type(x) is Ref:
                x.val = build(pat, frame)
                self.push(x)
                return True
            if type(x) is not tuple or len(x) != len(pat.args) + 1 or x[0] != pat.name:
                return False
            for i, arg in enumerate(pat.args, 1):
                if not self._match(x[i], arg, frame):
                    return False
            return True
        if type(x) is Ref:
            x.val = pat
            self.push(x)
            return True
        return same_constant(x, pat)


def same_constant(x: RTerm, c: Term) -> bool:
    """Whether bound term ``x`` is the constant ``c``: same type and value, and for 0.0 the
    same sign (Prolog tells -0.0 from 0.0).
    """
    if type(x) is not type(c) or x != c:
        return False
    return type(c) is not float or c != 0 or str(x) == str(c)


#: Run-time terms that are their compiled selves: built by taking them as they are.
_ATOMIC = frozenset({str, int, float, Str})


def fact_row(args: tuple[Term, ...], nvars: int) -> tuple:
    """The row of a fact with head arguments ``args`` and ``nvars`` variables: ``(0, v1,
    ..., vn)`` with its ground arguments built once, or ``(nvars, patterns)``.
    """
    if nvars:
        return (nvars, args)
    atomic = _ATOMIC
    return (0, *[a if type(a) in atomic else build(a, []) for a in args])


def _index(
    rows: tuple[Row, ...], heads: Sequence[tuple[Term, ...] | None], i: int
) -> tuple[dict, tuple]:
    """Rows by the key of their argument ``i``, each key's rows merged in order with the
    rows that have a variable there (or are rules); and those alone, for unknown keys.
    """
    positions: dict[object, list[int]] = {}
    open_rows: list[int] = []
    for pos, head in enumerate(heads):
        if head is None:
            open_rows.append(pos)
            continue
        t = head[i]
        tt = type(t)
        if tt is Struct:
            key: object = (t.name, len(t.args) + 1)  # type: ignore[union-attr]
        elif tt is Var:
            open_rows.append(pos)
            continue
        else:
            key = (tt, t)
        own = positions.get(key)
        if own is None:
            positions[key] = [pos]
        else:
            own.append(pos)
    by: dict[object, tuple] = {}
    for key, own in positions.items():
        merged = sorted(own + open_rows) if open_rows else own
        by[key] = tuple([rows[p] for p in merged])
    return by, tuple([rows[p] for p in open_rows])
