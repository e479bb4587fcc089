"""Run-time terms, unification and the trail (paper §3.1: goal reduction by unification).

The compiler's terms (:mod:`posplan.compiler.terms`) are immutable and numbered by clause
slot; at run time a clause's variables are :class:`Ref` cells, bound by assignment and
unbound again on backtracking from the :data:`Trail`. Compound terms are plain tuples
``(name, arg1, ..., argN)``, which Python builds and takes apart faster than any class;
atoms stay ``str``, numbers ``int``/``float``, strings :class:`~posplan.compiler.terms.Str`.
A list is ``('[|]', Head, Tail)`` ending in ``'[]'``, as in the compiled program.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import TypeAlias

from posplan.compiler.terms import CONS, Str, Struct, Term, Var
from posplan.errors import PosplanError

__all__ = [
    "RTerm",
    "Ref",
    "Trail",
    "build",
    "deref",
    "resolve",
    "make_unify",
    "undo",
]


class CyclicTermError(PosplanError):
    """A term that contains itself, which cannot be written out (no occurs check)."""


_serial = itertools.count().__next__


class Ref:
    """A logic variable: ``val`` is None while unbound, else the term it is bound to;
    ``age`` orders variables in the standard order (older first, as in SWI-Prolog).
    """

    __slots__ = ("val", "age")

    def __init__(self) -> None:
        self.val: RTerm | None = None
        self.age = _serial()

    def __repr__(self) -> str:
        return f"Ref({self.val!r})" if self.val is not None else f"_R{id(self) % 100000}"


#: A run-time term: a :class:`Ref` cell (unbound, or bound to another run-time term), an atom
#: ``str``, a number ``int``/``float``, a string :class:`~posplan.compiler.terms.Str`, or a
#: compound term as a tuple ``(name, arg1, ..., argN)`` of its name and run-time terms. Never
#: a compiled :class:`~posplan.compiler.terms.Struct` or :class:`~posplan.compiler.terms.Var`
#: (:func:`build` makes those into tuples and Refs). Written out only for type checkers.
RTerm: TypeAlias = "Ref | Str | str | int | float | tuple[RTerm, ...]"

#: The type of the trail: every variable bound since the oldest choice point, in order.
Trail = list


def deref(t: RTerm) -> RTerm:
    """``t`` with bound variables followed to their values."""
    while type(t) is Ref:
        v = t.val
        if v is None:
            return t
        t = v
    return t


#: Pairs of subterms a unification goes through before it asks ``check`` whether to go on.
CHECK_EVERY = 1 << 20


def make_unify(
    trail: list[Ref], check: Callable[[], None] | None = None
) -> Callable[[RTerm, RTerm], bool]:
    """A unifier that records its bindings on ``trail`` (no occurs check, as in Prolog).

    Arguments of compound terms are unified iteratively with an explicit stack, so long
    lists do not exhaust Python's recursion limit. Every :data:`CHECK_EVERY` pairs it calls
    ``check`` (which may raise): two cyclic terms would otherwise be unified forever.
    """
    push = trail.append

    def unify(a: RTerm, b: RTerm) -> bool:
        stack = None
        pairs = 0
        while True:
            while type(a) is Ref:
                v = a.val
                if v is None:
                    break
                a = v
            while type(b) is Ref:
                v = b.val
                if v is None:
                    break
                b = v
            if a is not b:
                ta = type(a)
                if ta is Ref:
                    a.val = b
                    push(a)
                elif type(b) is Ref:
                    b.val = a
                    push(b)
                elif ta is tuple:
                    n = len(a)
                    if type(b) is not tuple or len(b) != n or a[0] != b[0]:
                        return False
                    if stack is None:
                        stack = []
                    # Unify the last arguments in the loop, the others from the stack:
                    # a list's tail is then handled without growing the stack.
                    for i in range(1, n - 1):
                        stack.append((a[i], b[i]))
                    a = a[n - 1]
                    b = b[n - 1]
                    pairs += 1
                    if pairs >= CHECK_EVERY and check is not None:
                        check()
                        pairs = 0
                    continue
                elif ta is not type(b) or a != b:
                    return False
                elif ta is float and a == 0 and str(a) != str(b):
                    return False  # -0.0 and 0.0 are different terms in Prolog
            if not stack:
                return True
            a, b = stack.pop()

    return unify


def undo(trail: list[Ref], mark: int) -> None:
    """Unbind every variable bound since the trail had length ``mark``."""
    while len(trail) > mark:
        trail.pop().val = None


def build(term: Term, frame: list[RTerm | None]) -> RTerm:
    """The run-time form of a compiled term, its variable slots taken from ``frame`` (a
    list of Refs or None, filled in with fresh Refs where None).
    """
    if isinstance(term, Var):
        ref = frame[term.slot]
        if ref is None:
            ref = frame[term.slot] = Ref()
        return ref
    if isinstance(term, Struct):
        if term.name == CONS and len(term.args) == 2:
            # Lists iteratively: a long list literal must not recurse once per item.
            items = []
            while isinstance(term, Struct) and term.name == CONS and len(term.args) == 2:
                items.append(build(term.args[0], frame))
                term = term.args[1]
            out = build(term, frame)
            for item in reversed(items):
                out = (CONS, item, out)
            return out
        return (term.name, *[build(a, frame) for a in term.args])
    return term


def resolve(t: RTerm, names: dict[int, Var] | None = None) -> Term:
    """A fully dereferenced copy of a run-time term as a compiled term. Unbound variables
    become :class:`Var` numbered in order of first appearance (shared through ``names``,
    keyed by ``id`` of the Ref, so several answers can be resolved consistently).

    Iterative, so terms nested far deeper than Python's recursion limit resolve too.
    """
    if names is None:
        names = {}
    # Work items: ("in", term) to visit, ("out", name, n) to build from the last n results.
    results: list[Term] = []
    work: list[tuple] = [("in", t)]
    # The bound variables whose values are being copied: meeting one again inside its own
    # value means the term is cyclic (`X = f(X)`, allowed without an occurs check).
    open_refs: set[int] = set()
    while work:
        item = work.pop()
        if item[0] == "out":
            _, name, n = item
            args = tuple(results[len(results) - n :])
            del results[len(results) - n :]
            results.append(Struct(name, args))
            continue
        if item[0] == "close":
            open_refs.discard(item[1])
            continue
        x = item[1]
        if type(x) is Ref and x.val is not None:
            chain = []
            while type(x) is Ref and x.val is not None:
                if id(x) in open_refs:
                    raise CyclicTermError(
                        "a cyclic term (a variable bound to a term that holds it)"
                    )
                chain.append(id(x))
                x = x.val
            if type(x) is tuple:
                open_refs.update(chain)
                work.extend(("close", r) for r in chain)
        if type(x) is Ref:
            var = names.get(id(x))
            if var is None:
                var = names[id(x)] = Var(len(names))
            results.append(var)
        elif type(x) is tuple:
            work.append(("out", x[0], len(x) - 1))
            # Arguments are visited left to right (pushed in reverse), so variables are
            # numbered in order of first appearance.
            for a in reversed(x[1:]):
                work.append(("in", a))
        else:
            results.append(x)
    return results[0]


def type_rank(t: RTerm) -> int:
    """The standard order of terms as SWI-Prolog 9 has it: Var < Number < String < Atom <
    Compound (its strings sort before its atoms).
    """
    tt = type(t)
    if tt is Ref:
        return 0
    if tt is int or tt is float:
        return 1
    if tt is Str:
        return 2
    if tt is str:
        return 3
    return 5


def compare(a: RTerm, b: RTerm) -> int:
    """-1, 0 or 1 as ``a`` is before, equal to or after ``b`` in the standard order.

    Numbers compare by value, an integer after an equal float (as in SWI-Prolog), -0.0
    before 0.0; variables by age, the older first;
    compound terms by arity, then name, then arguments left to right (iteratively).
    """
    stack = [(a, b)]
    # Pairs of bound variables already being compared: met again, they are equal so far
    # (how cyclic terms compare, and why comparing them ends).
    seen: set[tuple[int, int]] = set()
    while stack:
        x, y = stack.pop()
        if (type(x) is Ref and x.val is not None) or (type(y) is Ref and y.val is not None):
            key = (id(x), id(y))
            if key in seen:
                continue
            seen.add(key)
        x, y = deref(x), deref(y)
        c = _compare_top(x, y)
        if c is None:  # compound terms of one arity and name: their arguments decide
            stack.extend(reversed(list(zip(x[1:], y[1:]))))
        elif c:
            return c
    return 0


def _compare_top(a: RTerm, b: RTerm) -> int | None:
    if a is b:
        return 0
    ra, rb = type_rank(a), type_rank(b)
    if ra != rb:
        return -1 if ra < rb else 1
    if ra == 0:
        return -1 if a.age < b.age else 1
    if ra == 1:
        if a != b:
            return -1 if a < b else 1
        if type(a) is type(b):
            if type(a) is float and a == 0 and str(a) != str(b):
                return -1 if str(a) == "-0.0" else 1  # SWI: -0.0 @< 0.0
            return 0
        return 1 if type(a) is int else -1  # SWI: 1.0 @< 1
    if ra == 3:
        return (a > b) - (a < b)
    if ra == 2:
        return (a.value > b.value) - (a.value < b.value)
    if len(a) != len(b):
        return -1 if len(a) < len(b) else 1
    if a[0] != b[0]:
        return -1 if a[0] < b[0] else 1
    return None
