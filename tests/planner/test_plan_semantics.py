"""Finer points of the planner's Table 6 semantics (paper §3.1): built-ins, time binding,
what a protection is checked against, state restored on backtracking, readiness of
constraint groups, deductions, plug-in answers, and what failures say.
"""

from __future__ import annotations

import pytest

import posplan.planner.finite_domain as fd
from posplan.compiler.compile import compile_text
from posplan.compiler.writer import pretty
from posplan.planner.plan import Planner
from posplan.planner.simulated_world import SimulatedWorld
from posplan.planner.state import PlanFailed, PlanningError
from posplan.plugins import PluginSpec, plugins

SHED = """no prelude.
primitive open-door(Ag) [duration = 1.0]: initiates door-open.
primitive close-door(Ag) [duration = 1.0]: terminates door-open.
primitive fetch(Ag, Tool) [duration = 2.0]: initiates has(Ag, Tool).
primitive paint(Ag) [duration = 1.0]: initiates painted(Ag).
primitive wait(Ag, S) [duration = S]: initiates waited(Ag).
primitive wave(Ag) [duration = 1.0]: initiates waved(Ag).
relation never.
rule fetch_tool:
    holdat(door-open, T2), happen(fetch(Ag, Tool), [T1, T2])
    => achieve(Ag, has(Ag, Tool), [T1, T2]).
"""


@pytest.fixture(autouse=True, scope="module")
def _finite_domain_constraints():
    fd.register()
    yield
    plugins.reset()


def plan(text: str, task: str, world: str = "", **options):
    program = compile_text(text, "t.rules", use_cache=False)
    return Planner(program, SimulatedWorld.from_text(world), **options).plan_task(task)


def chart(result) -> list[tuple[str, float, float]]:
    return [(pretty(e.action), e.start, e.end) for e in result.chart]


def test_prolog_builtins_in_planning_rules():
    text = SHED + "task t(Ag, X): X is 1 + 2, happen(wait(Ag, X), [T0, T1]), \\+ ag = bo.\n"
    result = plan(text, "t(ag, X)")
    assert result.bindings == {"X": 3}
    assert chart(result) == [("wait(ag, 3)", 0.0, 3.0)]


def test_a_condition_met_by_horn_rules_keeps_their_bindings():
    text = (
        "no prelude.\nrelation ok(X: term).\nq(1). q(2). s(a, 1). s(b, 3).\n"
        "ok(X) :- q(Y), s(X, Y).\ntask c(Ag, X): holdat(ok(X), T0).\n"
    )
    planner = Planner(compile_text(text, use_cache=False))
    assert [r.bindings["X"] for r in planner.solutions_for_task("c(ag, X)")] == ["a"]


def test_a_fact_made_true_by_an_action_holds_only_after_it():
    text = SHED + (
        "task early(Ag): happen(open-door(Ag), [T0, T1]), holdat(door-open, T3),\n"
        "    happen(fetch(Ag, hammer), [T2, T3]), T3 < T0.\n"
    )
    with pytest.raises(PlanFailed, match="inconsistent ordering"):
        plan(text, "early(ag)")


def test_only_the_action_that_breaks_a_protection_is_ordered_after_it():
    text = SHED + (
        "task job(Ag): achieve(Ag, has(Ag, hammer), [T0, T1]), happen(close-door(Ag), [T2, T3]),\n"
        "    T4 < T1, happen(paint(Ag), [T4, T5]).\n"
    )
    result = plan(text, "job(ag)", "door-open.")
    assert result.retracted == ()
    assert ("paint(ag)", 0.0, 1.0) in chart(result)  # painting touches no door: unordered
    assert ("close-door(ag)", 2.0, 3.0) in chart(result)


def test_notes_and_orderings_of_a_failed_branch_do_not_survive_it():
    text = SHED + (
        "rule finish_closing [comfort = 1]: happen(close-door(Ag), [T1, T2]), ?never\n"
        "    => achieve(Ag, done(Ag), [T1, T2]).\n"
        "rule finish_painting [comfort = 2]: happen(paint(Ag), [T1, T2])\n"
        "    => achieve(Ag, done(Ag), [T1, T2]).\n"
        "task job(Ag): achieve(Ag, has(Ag, hammer), [T0, T1]), achieve(Ag, done(Ag), [T2, T3]).\n"
    )
    result = plan(text, "job(ag)", "door-open.")
    assert all(p.restored_by == () for p in result.protections)
    notes = [n for node in result.tree.walk() for n in node.notes]
    assert not any("close-door" in n and "protected" in n for n in notes)
    assert any(n.startswith("tried first: finish_closing") for n in notes)


def test_checking_a_protection_binds_nothing():
    text = (
        "no prelude.\nprimitive prepare(Ag) [duration = 1.0]: initiates ready(b).\n"
        "primitive wave(Ag) [duration = 1.0]: initiates waved(Ag).\nrelation pick(X: term).\n"
        "rule get_ready: happen(prepare(Ag), [T1, T2]) => achieve(Ag, ready(_X), [T1, T2]).\n"
        "task t(Ag, X): achieve(Ag, ready(X), [T0, T1]), happen(wave(Ag), [T2, T3]),"
        " ?pick(X).\n"
    )
    assert plan(text, "t(ag, X)", "pick(c).").bindings == {"X": "c"}


def test_two_motions_are_shared_only_when_they_are_the_same_motion():
    text = (
        "no prelude.\nprimitive reach(Ag, Target) [duration = 1.0]: initiates busy(Ag).\n"
        "relation cup(X: term).\nrelation box(X: term).\n"
        "task two(Ag, A, B): happen(reach(Ag, A), [T0, T1]), happen(reach(Ag, B), [T2, T3]),"
        " ?cup(A), ?box(B).\n"
    )
    result = plan(text, "two(ag, A, B)", "cup(c1). box(b1).")
    assert sorted(a for a, _, _ in chart(result)) == ["reach(ag, b1)", "reach(ag, c1)"]


def test_time_variables_unify_before_they_are_points():
    text = SHED + (
        "rule instant: happen(wave(Ag), [T, T2]) => achieve(Ag, ready(Ag), [T, T]).\n"
        "task instant(Ag): achieve(Ag, ready(Ag), [T0, T1]).\n"
        "task at(Ag): happen(wave(Ag), [2.5, T1]).\n"
        "task again(Ag): happen(wave(Ag), [T0, T1]), T2 >= 0, T3 >= 0,"
        " happen(wave(Ag), [T2, T3]).\n"
    )
    assert chart(plan(text, "instant(ag)")) == [("wave(ag)", 0.0, 1.0)]
    assert chart(plan(text, "at(ag)")) == [("wave(ag)", 2.5, 3.5)]
    result = plan(text, "again(ag)")
    assert chart(result) == [("wave(ag)", 0.0, 1.0)]
    assert result.tree.children[-1].how == "shared action"


@pytest.mark.parametrize(
    ("task", "expected"),
    [
        # A constraint on values known already is checked, not waved through.
        ("ground(Ag, X): ?val(X), fd-less(X, 3).", None),
        # A negation waits for the values it is about: X = 1 is bad, so X = 2.
        ("pick(Ag, X): fd-in(X, 1, 3), ?not bad(X).", {"X": 2}),
        # An action needs X: the group is solved before it; the later constraint is then
        # checked against each candidate, and none passes.
        ("t(Ag, X): fd-in(X, 1, 3), happen(wait(Ag, X), [T0, T1]), fd-less(X, 1).", None),
    ],
)
def test_constraint_groups_are_solved_when_their_values_are_needed(task, expected):
    text = SHED + "relation val(X: number).\nrelation bad(X: number).\ntask " + task + "\n"
    name = task.split(":")[0].replace("Ag", "ag")
    solver = [fd.FiniteDomainSolver()]
    if expected is None:
        with pytest.raises(PlanFailed):
            plan(text, name, "val(5). bad(1).", solvers=solver)
    else:
        assert plan(text, name, "val(5). bad(1).", solvers=solver).bindings == expected


def test_deduced_effects_stay_and_a_moved_part_leaves_its_old_place():
    text = (
        "task carry(Ag, Obj, A, B):\n"
        "    happen(grasp(Ag, Ag.right_hand, Obj), [T0, T1]),\n"
        "    happen(move(Ag, Ag.right_shoulder, Ag.right_hand, A), [T1, T2]),\n"
        "    happen(release(Ag, Ag.right_hand, Obj), [T2, T3]),\n"
        "    happen(move(Ag, Ag.right_shoulder, Ag.right_hand, B), [T3, T4]).\n"
    )
    world = "positioned-at(block, table). positioned-at(ag.right_hand, table)."
    result = plan(text, "carry(ag, block, shelf, home)", world)
    facts = {pretty(f) for f in result.facts}
    assert "positioned-at(ag.right_hand, home)" in facts
    assert "positioned-at(ag.right_hand, shelf)" not in facts  # the hand moved on
    assert "positioned-at(block, shelf)" in facts  # put down there, and it stays
    # A deduced position replaces the old one: the prelude's motions make positioned-at a
    # fluent of one value at a time (they terminate the part's old place).
    assert "positioned-at(block, table)" not in facts
    assert not any(f.startswith("holding(") for f in facts)


def test_a_plugin_answer_may_leave_a_variable_open():
    text = "no prelude.\nrelation seen(P: term).\ntask u(Ag, P): ?seen(P).\n"
    echo = PluginSpec("relation", "seen", (("P", "term"),), lambda world, p: [(p,)])
    program = compile_text(text, use_cache=False)
    result = Planner(program, SimulatedWorld(relations={"seen/1": echo})).plan_task("u(ag, P)")
    assert pretty(result.bindings["P"]) == "_A"


def test_a_non_ground_effect_is_a_clear_error():
    text = SHED + (
        "primitive reach(Ag, Target) [duration = 1.0]: initiates touching(Ag, Target).\n"
        "task t(Ag, X): happen(reach(Ag, X), [T0, T1]).\n"
    )
    with pytest.raises(PlanningError, match="the effect touching.ag, _A. of reach is not ground"):
        plan(text, "t(ag, X)")


def test_a_looping_horn_query_is_a_planning_error_with_the_rule_stack():
    text = (
        "no prelude.\nloop(X) :- loop(X).\n"
        "rule via_loop: ?loop(Ag) => achieve(Ag, spun(Ag), [T1, T2]).\n"
        "task t(Ag): achieve(Ag, spun(Ag), [T0, T1]).\n"
    )
    with pytest.raises(PlanningError) as caught:
        plan(text, "t(ag)")
    assert "budget" in str(caught.value) and "rule stack: via_loop" in str(caught.value)


def test_the_explanation_follows_the_branch_that_got_furthest():
    text = (
        "no prelude.\nprimitive reach(Ag, Pivot) [duration = 1.0]: initiates touching(Ag).\n"
        "relation never.\nrelation flexible(Ag: term).\n"
        "rule stretch [comfort = 1]: achieve(Ag, loose(Ag), [T1, T1])\n"
        "    => achieve(Ag, touching(Ag), [T1, T2]).\n"
        "rule warm_up: ?flexible(Ag) => achieve(Ag, loose(Ag), [T1, T2]).\n"
        "rule bend [comfort = 2]: happen(reach(Ag, waist), [T1, T2])\n"
        "    => achieve(Ag, touching(Ag), [T1, T2]).\n"
        "task t(Ag): achieve(Ag, touching(Ag), [T0, T1]), ?never.\n"
    )
    with pytest.raises(PlanFailed) as caught:
        plan(text, "t(ag)")
    assert "?never has no answer in the world" in caught.value.render()


def test_a_relation_that_does_not_hold_is_not_a_constraint():
    text = "no prelude.\nrelation door-open.\ntask t(Ag): achieve(Ag, door-open, [T0, T1]).\n"
    with pytest.raises(PlanFailed, match="door-open does not hold and no rule achieves it"):
        plan(text, "t(ag)")


def test_one_planner_plans_one_task_at_a_time():
    program = compile_text(SHED + "task w(Ag): happen(wave(Ag), [T0, T1]).\n", use_cache=False)
    planner = Planner(program)
    first = planner.solutions_for_task("w(ag)")
    next(first)
    with pytest.raises(PlanningError, match="still enumerating"):
        next(planner.solutions_for_task("w(ag)"))
    first.close()
    assert chart(planner.plan_task("w(ag)")) == [("wave(ag)", 0.0, 1.0)]
