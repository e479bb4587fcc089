"""Compiled terms: the plain data a :class:`~posplan.compiler.program.Program` is made of.

Atoms are Python ``str``, numbers are ``int`` or ``float``; variables are numbered slots of
their clause (:class:`Var`), double-quoted strings are :class:`Str`, compound terms are
:class:`Struct`. Lists are ``'[|]'(Head, Tail)`` ending in ``'[]'``, as in SWI-Prolog 7, and
the paper's part paths (``Ag.Hand``) are ``'$part'(Ag, Hand)``. Everything is immutable and
hashable, so clauses can be shared by any number of planner runs.
"""

from __future__ import annotations

from dataclasses import dataclass

NIL = "[]"
CONS = "[|]"
PART = "$part"


@dataclass(frozen=True, slots=True)
class Var:
    """Variable number ``slot`` of its clause (0-based)."""

    slot: int


@dataclass(frozen=True, slots=True)
class Str:
    """A double-quoted string (distinct from the atom of the same text)."""

    value: str


@dataclass(frozen=True, slots=True)
class Struct:
    """A compound term ``name(args...)``."""

    name: str
    args: tuple[Term, ...]

    @property
    def indicator(self) -> str:
        return f"{self.name}/{len(self.args)}"


Term = str | int | float | Var | Str | Struct


def indicator(term: Term) -> str | None:
    """``name/arity`` of an atom or compound term; None for anything else."""
    if isinstance(term, Struct):
        return f"{term.name}/{len(term.args)}"
    if isinstance(term, str):
        return f"{term}/0"
    return None


def slots_of(term: Term) -> set[int]:
    """The variable slots that occur in ``term`` (iteratively: terms may nest deeply)."""
    out: set[int] = set()
    stack = [term]
    while stack:
        t = stack.pop()
        if isinstance(t, Var):
            out.add(t.slot)
        elif isinstance(t, Struct):
            stack.extend(t.args)
    return out


def make_list(items: list[Term] | tuple[Term, ...], tail: Term = NIL) -> Term:
    result = tail
    for item in reversed(items):
        result = Struct(CONS, (item, result))
    return result


def list_items(term: Term) -> tuple[list[Term], Term]:
    """The items of a (possibly partial) list and what ends it (``'[]'`` when proper)."""
    items: list[Term] = []
    while isinstance(term, Struct) and term.name == CONS and len(term.args) == 2:
        items.append(term.args[0])
        term = term.args[1]
    return items, term


def first_arg_key(term: Term) -> str | None:
    """The first-argument index key of a call or head: ``a:name`` for an atom, ``n:3`` for a
    number, ``s:text`` for a string, ``f:name/2`` for a compound; None for a variable or when
    there is no first argument.
    """
    if not isinstance(term, Struct) or not term.args:
        return None
    return term_key(term.args[0])


def term_key(term: Term) -> str | None:
    if isinstance(term, Var):
        return None
    if isinstance(term, str):
        return "a:" + term
    if isinstance(term, bool):  # never produced by the parser; guard the int branch
        return None
    if isinstance(term, (int, float)):
        return f"n:{term!r}"
    if isinstance(term, Str):
        return "s:" + term.value
    return f"f:{term.name}/{len(term.args)}"
