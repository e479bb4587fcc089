"""Asking the current world (paper §3.1, Table 6 step 2.1: "try to find if it is true with
respect to the current world *World*"), and the Prolog built-ins of planning rules.

A term holds by the Horn rules of the program (run by the engine), by a fact of the world,
or, for a relation with no facts in the world, by its Python plug-in. Every way it holds is
one solution, its bindings on the shared trail; the caller undoes them.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from posplan.compiler.terms import Var
from posplan.engine.arith import compare_numbers, evaluate
from posplan.engine.errors import EngineError
from posplan.engine.runtime import Ref, RTerm, build, compare, deref, resolve
from posplan.planner.simulated_world import fact_key
from posplan.planner.state import Goal

if TYPE_CHECKING:
    from posplan.planner.search import SearchState

COMPARISONS = frozenset({"<", "=<", ">", ">=", "=:=", "=\\="})
ORDER = {"==": 0, "\\==": 0, "@<": -1, "@>": 1, "@=<": -1, "@>=": 1}


def ask(state: SearchState, term: RTerm, goal: Goal | None = None) -> Iterator[None]:
    """Each way ``term`` holds now; an engine error becomes a planning error at ``goal``."""
    term = deref(term)
    key = fact_key(term)
    args = term[1:] if type(term) is tuple else ()
    engine = state.engine
    if key in engine.names:
        gen = engine.ns[engine.names[key]](*args, 0)
        try:
            yield from engine.run(gen, [])
        except EngineError as e:
            if goal is None:
                raise
            raise state.error(goal, e.message) from None
    facts = state.world.facts(key)
    for fact in facts:
        mark = len(state.trail)
        if state.unify(term, fact):
            yield None
        state.undo_to(mark)
    spec = state.world.relations.get(key)
    if spec is not None and not facts:  # facts of a relation stand for its plug-in
        names: dict[int, Var] = {}
        resolved = tuple(resolve(a, names) for a in args)
        # An answer may echo the call's variables: map them back to the caller's.
        frame: list[RTerm | None] = [None] * len(names)
        for ref_id, var in names.items():
            frame[var.slot] = _ref_by_id(args, ref_id)
        for answer in state.world.answers(spec, resolved):
            mark = len(state.trail)
            if all(state.unify(a, build(v, frame)) for a, v in zip(args, answer)):
                yield None
            state.undo_to(mark)


def _ref_by_id(args: tuple[RTerm, ...], ref_id: int) -> Ref | None:
    stack = list(args)
    while stack:
        t = deref(stack.pop())
        if type(t) is Ref:
            if id(t) == ref_id:
                return t
        elif type(t) is tuple:
            stack.extend(t[1:])
    return None


def holds(state: SearchState, term: RTerm, goal: Goal | None = None) -> bool:
    """Whether ``term`` holds now, leaving no binding behind."""
    mark = len(state.trail)
    answers = ask(state, term, goal)
    try:
        return next(answers, False) is not False
    finally:
        answers.close()
        state.undo_to(mark)


def builtin(state: SearchState, term: RTerm) -> bool:
    """A Prolog built-in of a planning rule: ``=``, ``\\=``, ``==``, ``\\==``, the standard
    order, ``is`` and the arithmetic comparisons (bindings stay on the trail).
    """
    if term == "true":
        return True
    if term in ("fail", "false"):
        return False
    op, a, b = term[0], term[1], term[2]
    if op == "=":
        return state.unify(a, b)
    if op == "\\=":
        mark = len(state.trail)
        ok = not state.unify(a, b)
        state.undo_to(mark)
        return ok
    if op == "is":
        return state.unify(a, evaluate(b))
    if op in COMPARISONS:
        return compare_numbers(op, a, b)
    if op in ORDER:
        c = compare(a, b)
        if op == "==":
            return c == 0
        if op == "\\==":
            return c != 0
        return c == ORDER[op] or (op in ("@=<", "@>=") and c == 0)
    raise ValueError(f"no built-in {op}/2")
