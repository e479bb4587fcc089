"""Table 6 step 2.4, *Action Encountered*, and *Check-Consistency-of-Plan* (paper §3.1).

``happen(Act, [T1, T2])``: the times are bound to those of an action of the same type the
plan already has (the same motion serves both goals), or to new time constants with
``T2 - T1`` the primitive's duration. The new action is added to *CurrPlan*, and then
Check-Consistency-of-Plan: (1) its effects, and what the deduction rules conclude from them,
are forward-chained into the *World*; (2) each protected condition that no longer holds is
restored by ordering the action after the protected interval, when the temporal network
allows it, or else retracted: taken out of *Protection* and queued to be achieved again,
after the action.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from posplan.compiler.terms import Struct, Var
from posplan.planner.arith import EvalError, evaluate
from posplan.planner.runtime import Ref, build, deref, resolve
from posplan.planner.temporal import Difference
from posplan.planner.world import fact_key
from posplan.planner.writer import pretty

if TYPE_CHECKING:
    from posplan.planner.search import Goal, SearchState

#: How many rounds of forward chaining the deduction rules may take (they are Horn rules
#: over a finite world, so a fixpoint comes much sooner; this guards against mistakes).
MAX_CHAIN_ROUNDS = 100


def step_action(state: SearchState, goal: Goal, rest) -> Iterator[None]:
    term = deref(goal.term)
    act = deref(term[1])
    key = fact_key(act)
    prim = state.program.primitives.get(key)
    if prim is None:
        raise state.error(goal, f"`{key}` is not a declared primitive motion")
    bounds = state.interval_items(term[2])
    if bounds is None:
        raise state.error(goal, "the interval of happen is a list [T1, T2]")
    start, end = bounds
    # The same motion already in the plan: share it (its times become this goal's times).
    for old in state.actions:
        if old.primitive == prim.name and _same(resolve(act), resolve(old.term)):
            mark = state.save()
            if state.unify(start, old.start) and state.unify(end, old.end):
                node = state.open(goal, "shared action")
                node.notes.append(f"the same motion as at {old.origin}")
                yield from state.plan(rest)
            else:
                state.fail(goal, f"{pretty(resolve(act))} is in the plan at other times")
            state.restore(mark)
    # A new action.
    mark = state.save()
    start, end = state.clock.point(start), state.clock.point(end)
    duration = _duration(state, prim, act, goal)
    if not state.stn.add(Difference(start[1], end[1], lo=duration, hi=duration)):
        why = state.stn.conflict(Difference(start[1], end[1], lo=duration, hi=duration))
        state.fail(goal, f"{prim.name} takes {duration:g} s, but {why}")
        state.restore(mark)
        return
    from posplan.planner.search import Action

    node = state.open(goal, "action")
    action = Action(act, prim.name, start, end, goal.origin, node)
    state.actions = (*state.actions, action)
    ok, again = check_consistency(state, action, prim)
    if ok:
        queue = rest
        for extra in reversed(again):
            queue = (extra, queue)
        yield from state.plan(queue)
    state.restore(mark)


def _same(a: Any, b: Any) -> bool:
    return a == b


def _duration(state: SearchState, prim, act: Any, goal: Goal) -> float:
    props = dict(prim.properties)
    if "duration" not in props:
        return 0.0
    frame: list[Any] = [None] * len(prim.var_names)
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


def check_consistency(state: SearchState, action, prim) -> tuple[bool, list]:
    """Check-Consistency-of-Plan for a new action. Returns whether the plan stays
    consistent and the goals to achieve again (retracted protections).
    """
    apply_effects(state, action, prim)
    forward_chain(state)
    again: list = []
    kept = []
    for prot in state.protections:
        after = Difference(prot.end[1], action.start[1], lo=0.0)
        if state.stn.entails(after) or _holds(state, prot.fluent):
            kept.append(prot)
            continue
        label = f"{pretty(resolve(action.term))} after the protected interval"
        if state.stn.add(after):  # restored by an added ordering
            prot.restored_by = (*prot.restored_by, label)
            prot.node.notes.append(f"protected: ordered {label}")
            kept.append(prot)
            continue
        text = pretty(resolve(prot.fluent))
        state.retracted = (*state.retracted, f"{text} (by {pretty(resolve(action.term))})")
        prot.node.notes.append(f"retracted by {pretty(resolve(action.term))}")
        again.append(_achieve_again(state, prot, action))
    state.protections = tuple(kept)
    return True, again


def _achieve_again(state: SearchState, prot, action):
    """A retracted condition is achieved again between the action's end and the end of
    its protected interval.
    """
    from posplan.planner.search import Goal

    goal = prot.goal
    agent = prot.agent if prot.agent is not None else Ref()
    interval = ("[|]", action.end, ("[|]", prot.end, "[]"))
    term = ("achieve", agent, prot.fluent, interval)
    return Goal("goal", term, False, goal.origin, goal.parent, goal.depth, agent)


def _holds(state: SearchState, fluent: Any) -> bool:
    for _ in state.ask(fluent):
        return True
    return False


def apply_effects(state: SearchState, action, prim) -> None:
    """Step 1 (direct effects): conditions are judged in the world before the action;
    then what it terminates goes, and what it initiates comes.
    """
    frame: list[Any] = [None] * len(prim.var_names)
    mark = len(state.trail)
    state.unify(build(prim.pattern, frame), action.term)
    ending, starting = [], []
    for effect in prim.effects:
        if all(_condition(state, lit, frame) for lit in effect.conditions):
            fluent = resolve(build(effect.fluent, frame))
            (ending if effect.kind == "terminates" else starting).append(fluent)
    state.undo_to(mark)
    for fluent in ending:
        pattern = build(fluent, [None] * (max(_slots(fluent), default=-1) + 1))
        for fact in state.world.base_facts(fact_key(pattern)):
            m = len(state.trail)
            if state.unify(pattern, fact):
                state.world.remove(fact)
            state.undo_to(m)
    for fluent in starting:
        value = build(fluent, [])
        if _has_vars(value):
            message = f"the effect {pretty(fluent)} of {prim.name} is not ground"
            raise state.error(_goal_of(action), message)
        state.world.add(value)


def _slots(term: Any) -> list[int]:
    out, stack = [], [term]
    while stack:
        t = stack.pop()
        if isinstance(t, Var):
            out.append(t.slot)
        elif isinstance(t, Struct):
            stack.extend(t.args)
    return out


def _goal_of(action):
    from posplan.planner.search import Goal

    return Goal("action", action.term, False, action.origin, action.node, action.node.depth)


def _condition(state: SearchState, lit, frame: list) -> bool:
    term = build(lit.term, frame)
    held = _holds(state, term.__getitem__(1) if _is_holdat(term) else term)
    return held != lit.negated


def _is_holdat(t: Any) -> bool:
    return type(t) is tuple and t[0] == "holdat" and len(t) == 3


def _has_vars(t: Any) -> bool:
    stack = [t]
    while stack:
        x = deref(stack.pop())
        if type(x) is Ref:
            return True
        if type(x) is tuple:
            stack.extend(x[1:])
    return False


def forward_chain(state: SearchState) -> None:
    """Step 1 (deduced effects): the deduction rules, to a fixpoint, over the world."""
    world = state.world
    world.clear_derived()
    for _ in range(MAX_CHAIN_ROUNDS):
        new = []
        for clause in state.program.deductions:
            frame: list[Any] = [None] * clause.nvars
            head = build(clause.head, frame)
            body = [build(lit.term, frame) for lit in clause.body]
            for _ in _conjunction(state, body, [lit.negated for lit in clause.body]):
                fact = build(resolve(head), [])
                if not _has_vars(fact):
                    new.append(fact)
        added = [f for f in new if world.add(f, derived=True)]
        if not added:
            return


def _conjunction(state: SearchState, goals: list, negated: list) -> Iterator[None]:
    if not goals:
        yield None
        return
    first, rest = goals[0], goals[1:]
    if _is_holdat(first):
        first = first[1]
    if negated[0]:
        if not _holds(state, first):
            yield from _conjunction(state, rest, negated[1:])
        return
    for _ in state.ask(first):
        yield from _conjunction(state, rest, negated[1:])
