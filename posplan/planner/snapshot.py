"""The plan so far as a result (paper §3.1, Table 6: *CurrPlan* when the goal queue is
empty): the bindings of the task's variables, the goal tree, the chart of primitive motions,
the protected intervals, the solved constraint groups and the world's facts, every term
resolved and every time point given in seconds [s] (its earliest time in the temporal
network).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from posplan.compiler.terms import Struct, Term
from posplan.engine.runtime import deref, resolve
from posplan.planner.records import ChartEntry, GoalNode, PlanResult, ProtectionRecord
from posplan.planner.timing import TIME

if TYPE_CHECKING:
    from posplan.planner.search import SearchState


def snapshot(state: SearchState) -> PlanResult:
    """The plan ``state`` holds, with every term resolved and every time in seconds."""
    times = state.stn.earliest()
    at = lambda p: times.get(deref(p)[1], 0.0)  # noqa: E731
    chart = sorted(
        (
            ChartEntry(resolve(a.term), a.primitive, at(a.start), at(a.end), a.origin)
            for a in state.actions
        ),
        key=lambda e: (e.start, e.end),
    )
    protections = tuple(
        ProtectionRecord(resolve(p.fluent), at(p.start), at(p.end), p.restored_by)
        for p in state.protections
    )
    return PlanResult(
        {name: resolve(value) for name, value in state.bindings_of},
        _resolved_tree(state.root, times),
        tuple(chart),
        protections,
        state.solved,
        state.retracted,
        state.steps,
        tuple(state.world.all_facts()),
    )


def _resolved_tree(node: GoalNode, times: dict) -> GoalNode:
    """A copy of the tree with terms resolved and time points replaced by seconds."""
    term = _timed(resolve(node.term), times)
    out = GoalNode(
        node.kind,
        term,
        node.origin,
        node.depth,
        node.how,
        node.rule,
        node.negated,
        [],
        list(node.notes),
    )
    out.children = [_resolved_tree(c, times) for c in node.children]
    return out


def _timed(t: Term, times: dict) -> Term:
    if isinstance(t, Struct):
        if t.name == TIME and len(t.args) == 1:
            return times.get(t.args[0], 0.0)
        return Struct(t.name, tuple(_timed(a, times) for a in t.args))
    return t
