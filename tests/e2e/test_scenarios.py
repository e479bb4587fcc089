"""The scenarios of ``examples/`` planned end to end (paper §3.1–3.2, §2.2; issue: posture
planning end to end). Each test asserts the physics of the result, not only its status: the
hand at the target in the final key posture, no body segment inside a scene part, both feet on
the ground, the centre of mass over the support polygon at every key posture, joint limits,
and the primitives present in a consistent temporal order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from posplan.body.balance import balance_of, sole_corners
from posplan.compiler.terms import list_items
from posplan.compiler.writer import pretty
from posplan.pipeline.plan_task import TaskPlan, plan_task
from posplan.world.environment import Environment
from posplan.world.taskfile import load_task

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
_PLANS: dict[str, TaskPlan] = {}


def planned(name: str) -> TaskPlan:
    """Each scenario planned once for the whole module (planning takes seconds)."""
    if name not in _PLANS:
        _PLANS[name] = plan_task(load_task(EXAMPLES / name))
    return _PLANS[name]


def motions(plan: TaskPlan) -> list[tuple[str, float, float]]:
    return [(pretty(e.action), e.start, e.end) for e in plan.result.chart]


def first(plan: TaskPlan, prefix: str) -> tuple[str, float, float]:
    return next(m for m in motions(plan) if m[0].startswith(prefix))


def assert_physical(plan: TaskPlan, obj: str) -> None:
    """The physics every successful plan must meet."""
    assert plan.ok, plan.explanation and plan.explanation.render()
    env = Environment.from_task(plan.task)
    body = env.body
    target = plan.task.scene.object(obj).centre
    final = plan.keyframes[-1]
    hand = final.placement.hand
    assert np.linalg.norm(final.pose.point(hand) - target) <= 0.01
    for frame in plan.keyframes:
        pose = frame.pose
        # No segment inside any part (the hand may touch the object it grasps).
        hits = env.geometry.colliding_parts(pose, margin=0.0, ignore=(obj,))
        assert hits == (), (frame.label, hits[:2])
        # Both feet flat on the ground, the centre of mass over their support polygon.
        for side in ("left", "right"):
            assert np.allclose(sole_corners(pose, side)[:, 2], 0.0, atol=5e-3)
        assert balance_of(pose).margin >= -1e-3, frame.label
        q = pose.q
        assert np.all(q >= body.lower - 1e-6) and np.all(q <= body.upper + 1e-6)
    # The feet of the final posture stand where the plan's last steps put them.
    for side in ("left", "right"):
        steps = [
            e
            for e in plan.result.chart
            if e.primitive == "step" and pretty(e.action.args[1]) == f"agent.{side}_foot"
        ]
        if steps:
            placed = [float(v) for v in list_items(steps[-1].action.args[2])[0]]
            assert np.hypot(*(final.pose.point(f"{side}_foot")[:2] - placed[:2])) <= 0.03, side
    # Looking comes first, grasping follows the hand's motion, lifting comes last.
    hand_move = first(plan, f"move(agent, agent.pelvis, agent.{hand}")
    grasp, lift = first(plan, "grasp("), first(plan, "lift(")
    assert hand_move[2] <= grasp[1] + 1e-9 and grasp[2] <= lift[1] + 1e-9
    assert lift[2] == max(m[2] for m in motions(plan))


@pytest.mark.slow
def test_the_papers_scenario_looks_squats_and_bends_under_the_table():
    plan = planned("paper_table/task.toml")
    assert_physical(plan, "block")
    names = [m[0] for m in motions(plan)]
    # Look at the block: the top hides it, so the eyes are lowered, then turned to it.
    assert names[0].startswith("move(agent, agent.toes, agent.eyes")
    assert names[1].startswith("orient(agent, agent.waist, view-vector-of(agent.eyes)")
    # Step to a side from which the hand fits under the top, squat and bend, reach.
    assert any(n.startswith("step(agent, agent.left_foot") for n in names)
    final = plan.keyframes[-1]
    assert final.placement.mode == "squat-and-bend"
    # Placed beside the table, the body turns to face the block: past 45°, by stepping.
    turn = first(plan, "orient(agent, agent.toes, forward-axis-of(agent.pelvis)")
    assert turn[2] <= first(plan, "move(agent, agent.pelvis, agent.left_hand")[1] + 1e-9
    standing = Environment.from_task(plan.task).pose.point("pelvis")[2]
    assert final.pose.point("pelvis")[2] < standing - 0.1
    # §2.2 rule 4: the pelvis lowers while the hand moves (the two overlap in time).
    pelvis = [m for m in motions(plan) if m[0].startswith("move(agent, agent.toes, agent.pelvis")]
    lower = pelvis[-1]  # after the steps that carry it to the side, the lowering
    hand = first(plan, "move(agent, agent.pelvis, agent.left_hand")
    assert lower[1] < hand[2] and hand[1] < lower[2]
    # The key posture of the look: from the lowered eyes the top no longer hides the block.
    env = Environment.from_task(plan.task)
    block = plan.task.scene.object("block").centre
    looking = next(k for k in plan.keyframes if k.label == "looking")
    assert not env.sight.visible(env.pose.point("eyes"), block, ("block.body",))
    assert env.sight.visible(looking.pose.point("eyes"), block, ("block.body",))
    # The head stays clear of the table (collision discovery's "under table.top").
    assert "under table.top" in final.placement.placement.discovered


def test_an_object_on_the_open_floor_is_reached_by_bending():
    plan = planned("floor_object/task.toml")
    assert_physical(plan, "parcel")
    final = plan.keyframes[-1]
    assert final.placement.mode == "bend"  # §2.2 rule 6: bend rather than squat
    i = final.pose.body.param_index
    assert final.pose.q[i["RightLeg.flexion"]] <= np.radians(20) + 1e-6


def test_with_a_weak_waist_the_agent_squats_instead():
    plan = planned("floor_object/weak_waist.toml")
    assert_physical(plan, "parcel")
    final = plan.keyframes[-1]
    assert final.placement.mode == "squat-and-bend"
    i = final.pose.body.param_index
    body = final.pose.body
    # The knees bend deeply, the torso stays within its comfortable flexion.
    assert final.pose.q[i["RightLeg.flexion"]] > np.radians(45)
    assert final.pose.q[i["torso.flexion"]] <= body.comfort_upper[i["torso.flexion"]] + 1e-6
    bend = planned("floor_object/task.toml").keyframes[-1]
    assert final.pose.point("pelvis")[2] < bend.pose.point("pelvis")[2] - 0.1


def test_an_object_behind_the_agent_is_faced_with_steps_first():
    plan = planned("behind/task.toml")
    assert_physical(plan, "cup")
    names = [m[0] for m in motions(plan)]
    turn = first(plan, "orient(agent, agent.toes, forward-axis-of(agent.pelvis)")
    steps = [m for m in motions(plan) if m[0].startswith("step(") and m[2] <= turn[2] + 1e-9]
    assert len(steps) == 2  # past the 45° threshold the body turns by stepping
    look = first(plan, "orient(agent, agent.waist, view-vector-of(agent.eyes)")
    assert look[1] >= turn[2] - 1e-9  # the head turns once the body faces the cup
    assert names.index(look[0]) < names.index(first(plan, "grasp(")[0])


def test_an_object_far_under_a_big_table_is_looked_at_first():
    plan = planned("big_table/task.toml")
    assert_physical(plan, "ball")
    names = [m[0] for m in motions(plan)]
    # The viewing goal comes first: the eyes are lowered below the top, then turned.
    assert names[0].startswith("move(agent, agent.toes, agent.eyes")
    look = first(plan, "orient(agent, agent.waist, view-vector-of(agent.eyes)")
    assert look[2] <= first(plan, "move(agent, agent.pelvis, agent.")[1] + 1e-9
    # The hand gets under the top from the long side the ball is near (+y).
    final = plan.keyframes[-1]
    assert final.placement.placement.position[1] > 0.6  # the top's long side is at y = 0.6
    assert "under table.top" in final.placement.placement.discovered


def test_an_object_on_a_shelf_within_reach_is_reached_over_the_worktop():
    plan = planned("shelf/reachable.toml")
    assert_physical(plan, "box")
    final = plan.keyframes[-1]
    worktop = plan.task.scene.object("worktop").bounds
    # The agent stays in front of the worktop and leans over it.
    assert final.pose.point("pelvis")[0] < worktop[0][0]
    assert final.pose.point(final.placement.hand)[0] > worktop[0][0]


def test_an_object_out_of_reach_fails_naming_the_reach_constraint():
    plan = planned("shelf/out_of_reach.toml")
    assert not plan.ok
    text = plan.explanation.render()
    # The first line says the physical cause; the goals below it what failed, rounded.
    assert text.splitlines()[0] == (
        "no plan: the box at 2.450 m is above the right hand's highest reach, 2.133 m on "
        "tiptoe (0.317 m short)"
    )
    assert "?within-vertical-reach([1.5, 0, 2.45], agent.right_hand) has no answer" in text
    assert "no alternative achieves picked-up(box, agent.right_hand)" in text
    # Nothing moved: the reach is checked before the agent looks or steps.
    assert plan.steps < 20


def test_the_same_seed_gives_the_same_plan():
    again = plan_task(load_task(EXAMPLES / "floor_object/task.toml"))
    plan = planned("floor_object/task.toml")
    assert motions(again) == motions(plan)
    assert np.array_equal(again.keyframes[-1].pose.q, plan.keyframes[-1].pose.q)
