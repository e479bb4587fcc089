"""The planner's Table 6 behaviours on small domains (tests/data/planning/*.rules)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import posplan.planner.finite_domain as fd
from posplan.compiler.compile import compile_rules, compile_text
from posplan.compiler.writer import pretty
from posplan.planner.plan import Planner
from posplan.planner.simulated_world import SimulatedWorld
from posplan.planner.state import PlanBudgets, PlanFailed, PlanningError
from posplan.plugins import plugins

DATA = Path(__file__).resolve().parents[1] / "data" / "planning"
# The tool-shed example doubles as the domain for protection and retraction.
SHED = Path(__file__).resolve().parents[2] / "examples" / "tool_shed" / "shed.rules"


@pytest.fixture(autouse=True, scope="module")
def _finite_domain_constraints():
    """The finite-domain constraints, declared to the compiler for these tests only."""
    fd.register()
    yield
    plugins.reset()


def program(name: str):
    path = SHED if name == "tools" else DATA / f"{name}.rules"
    return compile_rules([path], use_cache=False)


def chart(result) -> list[tuple[str, float, float]]:
    return [(pretty(e.action), e.start, e.end) for e in result.chart]


def rules_used(result) -> list[str]:
    return [n.rule_name for n in result.tree.walk() if n.rule is not None]


# --- protection (2.3) and Check-Consistency-of-Plan (2.4) --------------------------------


def test_a_protection_broken_by_a_later_action_is_restored_by_an_ordering():
    world = SimulatedWorld.from_text("door-open. tool(hammer). tool(saw).")
    result = Planner(program("tools"), world).plan_task("fetch-and-close(ag, T)")
    assert result.bindings["T"] == "hammer"
    # Closing the door would break `door-open`, protected at the end of the fetch: the
    # planner orders the closing after it instead of letting the two overlap.
    assert chart(result) == [("fetch(ag, hammer)", 0.0, 2.0), ("close-door(ag)", 2.0, 3.0)]
    protected = {pretty(p.condition): p for p in result.protections}
    # The condition met in the world, and the goal the rule achieved, are both protected.
    assert set(protected) == {"door-open", "has(ag, hammer)"}
    assert protected["door-open"].restored_by == ("close-door(ag) after the protected interval",)
    assert (protected["door-open"].start, protected["door-open"].end) == (2.0, 2.0)
    assert result.retracted == ()


def test_a_protection_that_cannot_be_restored_is_retracted_and_achieved_again():
    world = SimulatedWorld.from_text("door-open. tool(hammer).")
    result = Planner(program("tools"), world).plan_task("close-first(ag, T)")
    assert result.retracted == ("door-open (by close-door(ag))",)
    # What stays protected: door-open as achieved again, and the fetched tool.
    assert {pretty(p.condition) for p in result.protections} == {"door-open", "has(ag, hammer)"}
    # The door is closed first (the task says so), then opened again before the fetch ends.
    assert chart(result) == [
        ("close-door(ag)", 0.0, 1.0),
        ("fetch(ag, hammer)", 0.0, 2.0),
        ("open-door(ag)", 1.0, 2.0),
    ]
    assert "open_door" in rules_used(result)
    assert ("door-open", True) in [(f, True) for f in result.facts]


def test_retraction_without_a_way_back_fails_with_an_explanation():
    rules = SHED.read_text().replace("rule open_door:", "rule open_door_never:\n    ?never,")
    rules += "\nrelation never.\n"
    prog = compile_text(rules, "tools-no-opening.rules", use_cache=False)
    world = SimulatedWorld.from_text("door-open. tool(hammer).")
    with pytest.raises(PlanFailed) as caught:
        Planner(prog, world).plan_task("close-first(ag, T)")
    text = caught.value.render()
    assert "door-open" in text
    assert "?never has no answer in the world" in text


def test_effects_with_conditions_and_terminations_change_the_world():
    prog = compile_text(
        SHED.read_text() + "\ntask give(Ag, Tool, Other):\n"
        "    achieve(Ag, has(Ag, Tool), [T0, T1]),\n"
        "    happen(hand-over(Ag, Tool, Other), [T2, T3]),\n"
        "    T1 =< T2.\n",
        "tools-give.rules",
        use_cache=False,
    )
    result = Planner(prog, SimulatedWorld.from_text("door-open. tool(saw).")).plan_task(
        "give(ag, saw, bo)"
    )
    facts = {pretty(f) for f in result.facts}
    assert "has(bo, saw)" in facts  # initiated: ag had the saw when handing it over
    assert "has(ag, saw)" not in facts  # terminated
    assert chart(result)[-1] == ("hand-over(ag, saw, bo)", 2.0, 2.5)


# --- temporal orderings (2.2) ----------------------------------------------------------------


def test_inconsistent_orderings_are_pruned_and_explained():
    world = SimulatedWorld.from_text("door-open. tool(hammer).")
    with pytest.raises(PlanFailed) as caught:
        Planner(program("tools"), world).plan_task("impossible(ag, T)")
    failure = caught.value.explanation.failure
    assert failure is not None
    assert "inconsistent ordering" in caught.value.render()
    assert re.search(
        r"(t\d+) - (t\d+) >= 2 already holds, so \1 - \2 < 1 cannot", caught.value.render()
    )
    assert failure.alternatives, "the alternatives tried are listed"


def test_an_inconsistent_alternative_is_pruned_and_the_next_one_used():
    prog = compile_text(
        """no prelude.
        primitive slow(Ag) [duration = 5.0]: initiates done(Ag).
        primitive quick(Ag) [duration = 1.0]: initiates done(Ag).
        rule slow_way [comfort = 1]:
            happen(slow(Ag), [T1, T2]) => achieve(Ag, done(Ag), [T1, T2]).
        rule quick_way [comfort = 2]:
            happen(quick(Ag), [T1, T2]) => achieve(Ag, done(Ag), [T1, T2]).
        task hurry(Ag): achieve(Ag, done(Ag), [T0, T1]), T1 - T0 =< 2.
        """,
        use_cache=False,
    )
    result = Planner(prog).plan_task("hurry(ag)")
    assert chart(result) == [("quick(ag)", 0.0, 1.0)]
    assert rules_used(result) == ["quick_way"]


# --- recursive reduction (3) in comfort order ----------------------------------------------


@pytest.mark.parametrize(
    ("target", "profiles", "expected"),
    [
        ("cup", (), "stretch"),  # reachable with the arm: the cheapest rule
        ("box", (), "bend"),  # low: bending is cheaper than squatting
        ("box", ("weak-waist",), "squat"),  # the profile makes bending dearer
    ],
)
def test_alternatives_are_tried_in_comfort_order(target, profiles, expected):
    world = SimulatedWorld.from_text("reachable-from(shoulder, cup).")
    result = Planner(program("comfort"), world, profiles=profiles).plan_task(f"touch(ag, {target})")
    assert rules_used(result) == [expected]


def test_backtracking_enumerates_the_alternatives_in_comfort_order():
    planner = Planner(program("comfort"), SimulatedWorld())
    used = [rules_used(r) for r in planner.solutions_for_task("touch(ag, box)")]
    assert used == [["bend"], ["squat"]]


def test_a_goal_nothing_achieves_lists_every_alternative_and_why():
    with pytest.raises(PlanFailed) as caught:
        Planner(program("comfort"), SimulatedWorld()).plan_task("touch(ag, moon)")
    failure = caught.value.explanation.failure
    names = [name for name, _ in failure.alternatives]
    assert names == ["stretch", "bend", "squat"]
    reasons = dict(failure.alternatives)
    assert "reachable-from(shoulder, moon) has no answer" in reasons["stretch"]
    assert "?low(moon) has no answer by the rules" in reasons["bend"]
    assert json.dumps(caught.value.explanation.to_json())


def test_the_same_motion_serves_two_goals():
    prog = compile_text(
        """no prelude.
        primitive wave(Ag) [duration = 1.0]: initiates seen(Ag).
        task greet(Ag): happen(wave(Ag), [T0, T1]), happen(wave(Ag), [T2, T3]), T2 >= 0.
        """,
        use_cache=False,
    )
    result = Planner(prog).plan_task("greet(ag)")
    assert chart(result) == [("wave(ag)", 0.0, 1.0)]
    assert [n.how for n in result.tree.children] == ["action", "shared action", "ordering"]


# --- deferred constraints (4) ---------------------------------------------------------------


def test_deferred_constraints_are_solved_together_and_retried_when_later_steps_fail():
    solver = fd.FiniteDomainSolver()
    result = Planner(program("pairs"), SimulatedWorld.from_text("target(10)."), [solver]).plan_task(
        "choose(ag, X, Y)"
    )
    # One group of four constraints, handed over once the query had bound Z to 10.
    assert len(solver.calls) == 1
    (group,) = solver.calls
    assert [pretty(c.term) for c in group.constraints] == [
        "fd-sum(_A, _B, 10)",
        "fd-in(_A, 0, 9)",
        "fd-in(_B, 0, 9)",
        "fd-less(_A, _B)",
    ]
    # X = 1 and X = 2 make the wait shorter than 3 s: the planner asked for more candidates.
    assert result.bindings == {"X": 3, "Y": 7}
    assert result.solved == (("finite-domain", str(group), {"X": "3", "Y": "7"}, None),)
    assert chart(result) == [("wait(ag, 3)", 0.0, 3.0)]


def test_a_group_no_solver_can_satisfy_is_named_in_the_explanation():
    with pytest.raises(PlanFailed) as caught:
        Planner(
            program("pairs"), SimulatedWorld.from_text("target(30)."), [fd.FiniteDomainSolver()]
        ).plan_task("choose(ag, X, Y)")
    failure = caught.value.explanation.failure
    assert failure.group is not None and "fd-sum(_A, _B, 30)" in failure.group
    assert "no values satisfy" in failure.reason


def test_a_constraint_without_a_solver_is_explained():
    with pytest.raises(PlanFailed) as caught:
        Planner(program("pairs"), SimulatedWorld.from_text("target(10).")).plan_task(
            "choose(ag, X, Y)"
        )
    assert "no solver accepts" in caught.value.render()


# --- budgets ----------------------------------------------------------------------------------


def test_a_left_recursive_rule_runs_out_of_depth_with_the_goal_and_rule_stack():
    with pytest.raises(PlanningError) as caught:
        Planner(program("comfort"), budgets=PlanBudgets(depth=30)).plan_task("spin(ag)")
    message = str(caught.value)
    assert "the planning depth budget (30 levels of the goal tree) ran out" in message
    assert "while reducing achieve(ag, dizzy(round), [_A, _B])" in message
    assert "rule stack: spin <- spin <- spin" in message


def test_the_step_budget_stops_the_search():
    with pytest.raises(PlanningError, match="planning steps budget .50 steps. ran out"):
        Planner(program("comfort"), budgets=PlanBudgets(steps=50, depth=10**6)).plan_task(
            "spin(ag)"
        )


def test_the_time_budget_stops_the_search():
    with pytest.raises(PlanningError, match="planning seconds budget"):
        Planner(
            program("comfort"), budgets=PlanBudgets(steps=10**9, depth=10**9, seconds=0.0)
        ).plan_task("spin(ag)")


# --- queries (2.1) and results ----------------------------------------------------------------


def test_negated_queries_are_negation_as_failure():
    prog = compile_text(
        """no prelude.
        relation broken(Tool: term).
        relation tool(Tool: term).
        primitive use(Ag, Tool) [duration = 1.0]: initiates used(Tool).
        rule use_tool: ?tool(Tool), ?not broken(Tool), happen(use(Ag, Tool), [T1, T2])
            => achieve(Ag, worked(Tool), [T1, T2]).
        task work(Ag, Tool): achieve(Ag, worked(Tool), [T0, T1]).
        """,
        use_cache=False,
    )
    world = SimulatedWorld.from_text("tool(hammer). tool(saw). broken(hammer).")
    result = Planner(prog, world).plan_task("work(ag, T)")
    assert result.bindings == {"T": "saw"}


def test_deduction_rules_are_forward_chained_after_an_action():
    prog = compile_text(
        """
        rule pick_and_place:
            happen(grasp(Ag, Ag.right_hand, Obj), [T1, T2]),
            happen(move(Ag, Ag.right_shoulder, Ag.right_hand, Goal), [T2, T3])
            => achieve(Ag, placed(Obj, Goal), [T1, T3]).
        task carry(Ag, Obj, Goal): achieve(Ag, placed(Obj, Goal), [T0, T1]).
        """,
        use_cache=False,
    )
    result = Planner(prog).plan_task("carry(ag, block, shelf)")
    facts = {pretty(f) for f in result.facts}
    assert "holding(ag, ag.right_hand, block)" in facts
    assert "positioned-at(ag.right_hand, shelf)" in facts
    assert "positioned-at(block, shelf)" in facts  # deduced by the prelude's `carried`
    assert chart(result) == [
        ("grasp(ag, ag.right_hand, block)", 0.0, 0.5),
        ("move(ag, ag.right_shoulder, ag.right_hand, shelf)", 0.5, 1.5),
    ]


def test_a_result_is_plain_data():
    world = SimulatedWorld.from_text("door-open. tool(hammer).")
    result = Planner(program("tools"), world).plan_task("fetch-and-close(ag, T)")
    data = json.loads(json.dumps(result.to_json()))
    assert data["bindings"] == {"T": "hammer"}
    assert [e["action"] for e in data["chart"]] == ["fetch(ag, hammer)", "close-door(ag)"]
    goal = data["tree"]["children"][0]
    assert goal["rule"] == "fetch_tool"
    assert [c["kind"] for c in goal["children"]] == ["query", "condition", "action"]


def test_an_unknown_task_is_a_clear_error():
    with pytest.raises(PlanningError, match=r"no task `fly/1` is declared \(tasks: "):
        Planner(program("tools")).plan_task("fly(ag)")


def test_planning_leaves_the_world_and_the_trail_as_they_were():
    world = SimulatedWorld.from_text("door-open. tool(hammer).")
    before = sorted(pretty(f) for f in world.all_facts())
    planner = Planner(program("tools"), world)
    first = planner.plan_task("close-first(ag, T)")
    assert "door-open" in {pretty(f) for f in first.facts}  # opened again in the plan
    assert sorted(pretty(f) for f in world.all_facts()) == before
    assert planner.trail == []
    # So the same planner plans the same way twice.
    assert planner.plan_task("close-first(ag, T)").chart == first.chart


def test_plan_goal_plans_a_task_goal_in_one_call():
    from posplan.planner.plan import plan_goal

    world = SimulatedWorld.from_text("door-open. tool(hammer).")
    result = plan_goal(program("tools"), "fetch-and-close(ag, T)", world=world)
    assert chart(result) == [("fetch(ag, hammer)", 0.0, 2.0), ("close-door(ag)", 2.0, 3.0)]
