"""Table 6 step 2.4, *Action Encountered*, and *Check-Consistency-of-Plan* (paper §3.1).

``happen(Act, [T1, T2])``: the times are bound to those of the same action already in the
plan (the same motion serves both goals), or to new time constants with ``T2 - T1`` the
primitive's duration. The new action is added to *CurrPlan*, then Check-Consistency-of-Plan:
(1) its effects, and what the deduction rules conclude from them, are forward-chained into
the *World*, each new fact stamped with the action's end; (2) each protected condition that
held before the action and no longer does is restored by ordering the action after the
protected interval, when the temporal network allows it, or else retracted: taken out of
*Protection* and queued to be achieved again, after the action.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
from typing import TYPE_CHECKING

from posplan.compiler.program import Literal, Primitive
from posplan.compiler.writer import pretty
from posplan.engine.arith import EvalError, evaluate
from posplan.engine.runtime import Ref, RTerm, build, deref, resolve
from posplan.planner.asking import ask, holds
from posplan.planner.simulated_world import fact_key
from posplan.planner.solver import variables_of
from posplan.planner.state import Action, Goal, Protected, Queue
from posplan.planner.temporal import Difference

if TYPE_CHECKING:
    from posplan.planner.search import SearchState

#: How many rounds of forward chaining the deduction rules may take (they are Horn rules
#: over a finite world, so a fixpoint comes much sooner; this guards against mistakes).
MAX_CHAIN_ROUNDS = 100


def step_action(state: SearchState, goal: Goal, rest: Queue) -> Iterator[None]:
    term = deref(goal.term)
    act = deref(term[1])
    key = fact_key(act)
    prim = state.program.primitives.get(key)
    if prim is None:
        raise state.error(goal, f"`{key}` is not a declared primitive motion")
    bounds = state.interval_items(term[2])
    if bounds is None:
        raise state.error(goal, "the interval of happen is a list [T1, T2]")
    # The same motion already in the plan: share it, its times becoming this goal's times.
    for old in state.actions:
        if old.primitive == prim.name and _variant(act, old.term):
            mark = state.save()
            if state.same_time(bounds[0], old.start) and state.same_time(bounds[1], old.end):
                node = state.open(goal, "shared action")
                state.note(node, f"the same motion as at {old.origin}")
                yield from state.plan(rest)
            else:
                state.fail(goal, f"{pretty(resolve(act))} is in the plan at other times")
            state.restore(mark)
    # A new action.
    mark = state.save()
    start, end = state.point(bounds[0], goal), state.point(bounds[1], goal)
    duration = _duration(state, prim, act, goal)
    fixed = Difference(start[1], end[1], lo=duration, hi=duration)
    if not state.stn.add(fixed):
        state.fail(goal, f"{prim.name} takes {duration:g} s, but {state.stn.conflict(fixed)}")
        state.restore(mark)
        return

    node = state.open(goal, "action")
    action = Action(act, prim.name, start, end, goal.origin, node)
    state.actions = (*state.actions, action)
    again = check_consistency(state, action, prim)
    queue = rest
    for extra in reversed(again):
        queue = (extra, queue)
    yield from state.plan(queue)
    state.restore(mark)


def _variant(a: RTerm, b: RTerm) -> bool:
    """The same term, variable for variable (resolved with one numbering)."""
    names: dict = {}
    return resolve(a, names) == resolve(b, names)


def _duration(state: SearchState, prim: Primitive, act: RTerm, goal: Goal) -> float:
    props = dict(prim.properties)
    if "duration" not in props:
        return 0.0
    frame: list[RTerm | None] = [None] * len(prim.var_names)
    mark = len(state.trail)
    state.unify(build(prim.pattern, frame), act)
    value = build(props["duration"], frame)
    try:
        seconds = float(evaluate(value))
    except EvalError as e:
        raise state.error(goal, f"the duration of {prim.name}: {e.message}") from None
    finally:
        state.undo_to(mark)
    if seconds < 0:
        raise state.error(goal, f"the duration of {prim.name} is negative ({seconds:g} s)")
    return seconds


def check_consistency(state: SearchState, action: Action, prim: Primitive) -> list[Goal]:
    """Check-Consistency-of-Plan for a new action: apply its effects, then restore or
    retract each protection it breaks. Returns the goals to achieve again.
    """
    held = [holds(state, p.fluent) for p in state.protections]
    apply_effects(state, action, prim)
    forward_chain(state, action.end)
    again: list[Goal] = []
    kept = []
    for prot, before in zip(state.protections, held):
        after = Difference(prot.end[1], action.start[1], lo=0.0)
        if not before or state.stn.entails(after) or holds(state, prot.fluent):
            kept.append(prot)  # not this action's doing, or it still holds
            continue
        act = pretty(resolve(action.term))
        if state.stn.add(after):  # restored by an added ordering
            label = f"{act} after the protected interval"
            kept.append(replace(prot, restored_by=(*prot.restored_by, label)))
            state.note(prot.node, f"protected: ordered {label}")
            continue
        state.retracted = (*state.retracted, f"{pretty(resolve(prot.fluent))} (by {act})")
        state.note(prot.node, f"retracted by {act}")
        again.append(_achieve_again(prot, action))
    state.protections = tuple(kept)
    return again


def _achieve_again(prot: Protected, action: Action) -> Goal:
    """A retracted condition is achieved again between the action's end and the end of
    its protected interval.
    """
    goal = prot.goal
    agent = prot.agent if prot.agent is not None else Ref()
    interval = ("[|]", action.end, ("[|]", prot.end, "[]"))
    term = ("achieve", agent, prot.fluent, interval)
    return Goal("goal", term, False, goal.origin, goal.parent, goal.depth, agent)


def apply_effects(state: SearchState, action: Action, prim: Primitive) -> None:
    """Step 1 (direct effects): conditions are judged in the world before the action;
    then what it terminates goes, and what it initiates comes, stamped with its end.
    """
    frame: list[RTerm | None] = [None] * len(prim.var_names)
    mark = len(state.trail)
    state.unify(build(prim.pattern, frame), action.term)
    ending, starting = [], []
    for effect in prim.effects:
        if all(_condition(state, lit, frame) for lit in effect.conditions):
            fluent = resolve(build(effect.fluent, frame))
            (ending if effect.kind == "terminates" else starting).append(fluent)
    state.undo_to(mark)
    for fluent in ending:
        pattern = build(fluent, [None] * (max(variables_of(fluent), default=-1) + 1))
        for fact in state.world.facts(fact_key(pattern)):
            m = len(state.trail)
            if state.unify(pattern, fact):
                state.world.remove(fact)
            state.undo_to(m)
    for fluent in starting:
        if variables_of(fluent):
            message = f"the effect {pretty(fluent)} of {prim.name} is not ground"
            raise state.error(_goal_of(action), message)
        state.world.add(build(fluent, []), action.end)


def _goal_of(action: Action) -> Goal:
    return Goal("action", action.term, False, action.origin, action.node, action.node.depth)


def _condition(state: SearchState, lit: Literal, frame: list[RTerm | None]) -> bool:
    term = build(lit.term, frame)
    held = holds(state, term[1] if _is_holdat(term) else term)
    return held != lit.negated


def _is_holdat(t: RTerm) -> bool:
    return type(t) is tuple and t[0] == "holdat" and len(t) == 3


def forward_chain(state: SearchState, producer: RTerm | None) -> None:
    """Step 1 (deduced effects): the deduction rules, forward-chained to a fixpoint; what
    they conclude is added to the world (and stays, as any effect does).
    """
    for _ in range(MAX_CHAIN_ROUNDS):
        new = []
        for clause in state.program.deductions:
            frame: list[RTerm | None] = [None] * clause.nvars
            head = build(clause.head, frame)
            body = [build(lit.term, frame) for lit in clause.body]
            for _ in _conjunction(state, body, [lit.negated for lit in clause.body]):
                fact = resolve(head)
                if not variables_of(fact):
                    new.append(build(fact, []))
        changed = False
        for fact in new:
            if fact_key(fact) in state.functional:
                _replace_value(state, fact)
            changed |= state.world.add(fact, producer)
        if not changed:
            return


def _replace_value(state: SearchState, fact: tuple) -> None:
    """A fluent of one value at a time: a new value ends the old ones."""
    for old in state.world.facts(fact_key(fact)):
        if old != fact and old[1:-1] == fact[1:-1]:
            state.world.remove(old)


def _conjunction(state: SearchState, goals: list[RTerm], negated: list[bool]) -> Iterator[None]:
    if not goals:
        yield None
        return
    first, rest = goals[0], goals[1:]
    if _is_holdat(first):
        first = first[1]
    if negated[0]:
        if not holds(state, first):
            yield from _conjunction(state, rest, negated[1:])
        return
    for _ in ask(state, first):
        yield from _conjunction(state, rest, negated[1:])
