"""One frame's posture: the running goals with the standing constraints, warm-started from
the frame before (paper §3.1, execution; §3.2-3.3, the body positioner;
:mod:`posplan.motion.frame_solve`).
"""

from __future__ import annotations

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.body.balance import ball_corners, convex_polygon, margin, sole_corners
from posplan.motion.execute import BALANCING_JOINTS
from posplan.motion.frame_solve import (
    FRAME_CLEARANCE,
    MOVING_MARGIN,
    STANDING,
    FrameSolver,
    Stance,
)
from posplan.motion.monitor import least_clearance
from posplan.solvers.body_clearance import scene_capsule_field
from posplan.solvers.goals import Balance, BodyClearance, FeetFixed, JointLimits, PointGoal
from posplan.world.collision import SceneGeometry
from posplan.world.scene import Scene, SceneObject, box

BODY = build_body()
REST = BODY.neutral()
NEUTRAL = Pose(BODY, REST)
SOLE = ("heel", "ball", "toes")
SOLVER = FrameSolver(BODY)


def _hand_goal(offset: tuple[float, float, float] = (0.03, 0.0, 0.02)) -> PointGoal:
    return PointGoal("right_hand", tuple(NEUTRAL.point("right_hand") + offset), name="reach")


def _sole_moved(pose: Pose, side: str, reference: Pose = NEUTRAL) -> float:
    return max(
        float(np.linalg.norm(pose.point(f"{side}_{p}") - reference.point(f"{side}_{p}")))
        for p in SOLE
    )


def test_a_stance_names_its_feet() -> None:
    assert Stance().name == "both" and Stance().sides == ("left", "right")
    assert Stance(("left",)).name == "left"
    assert Stance(("right",)).name == "right"


def test_the_standing_constraints() -> None:
    both = SOLVER.constraints(Stance(), None)
    assert [c.name for c in both] == list(STANDING[:3])  # no scene, no clearance
    feet, balance, limits = both
    assert isinstance(feet, FeetFixed) and feet.sides == ("left", "right")
    assert isinstance(balance, Balance) and balance.margin == MOVING_MARGIN
    assert balance.polygon is None and isinstance(limits, JointLimits)
    square = ((0.0, -0.1), (0.1, -0.1), (0.1, 0.1), (0.0, 0.1))
    one = SOLVER.constraints(Stance(("right",), square), _field(_scene()))
    assert one[0].sides == ("right",) and one[1].polygon == square
    assert isinstance(one[3], BodyClearance) and one[3].margin == FRAME_CLEARANCE
    assert [c.name for c in one] == list(STANDING)


def test_a_hand_goal_is_met_warm_started() -> None:
    goal = _hand_goal()
    solved = SOLVER.solve(REST, [goal], Stance(), None, BALANCING_JOINTS)
    assert solved.ok and solved.standing, solved.message
    assert solved.message == ""
    pose = Pose(BODY, solved.q)
    assert np.linalg.norm(pose.point("right_hand") - goal.target) <= goal.tolerance
    for side in ("left", "right"):
        assert _sole_moved(pose, side) < 1e-3
    assert solved.seconds > 0.0 and solved.placement is not None
    assert set(solved.feet) == {"left", "right"}
    # A second, nearby goal from the first's posture: met as well.
    nearer = _hand_goal((0.05, 0.0, 0.03))
    again = SOLVER.solve(solved.q, [nearer], Stance(), None, BALANCING_JOINTS)
    assert again.ok, again.message
    assert np.linalg.norm(Pose(BODY, again.q).point("right_hand") - nearer.target) <= 1e-3


def _swing(lift: tuple[float, float, float]) -> list[PointGoal]:
    return [
        PointGoal(f"left_{part}", tuple(NEUTRAL.point(f"left_{part}") + lift))
        for part in ("heel", "toes")
    ]


def test_on_one_foot_the_other_is_free_and_the_stance_foot_stays() -> None:
    goals = _swing((0.05, 0.0, 0.04))
    solved = SOLVER.solve(REST, goals, Stance(("right",)), None, BALANCING_JOINTS)
    assert solved.ok and solved.standing, solved.message
    pose = Pose(BODY, solved.q)
    for goal in goals:  # the swing foot met its goals: lifted and forward
        assert np.linalg.norm(pose.point(goal.point) - goal.target) <= 1e-3
    assert pose.point("left_heel")[2] > 0.035
    assert _sole_moved(pose, "right") < 1e-3  # the stance foot moved under a millimetre
    assert list(solved.feet) == ["right"]
    # The centre of mass over the stance foot's own sole.
    sole = convex_polygon(
        np.vstack([sole_corners(pose, "right"), ball_corners(pose, "right")])[:, :2]
    )
    assert margin(pose.com()[:2], sole) >= MOVING_MARGIN - 1e-4


def test_anchors_hold_a_foot_to_the_sole_points_given() -> None:
    first = SOLVER.solve(REST, [_hand_goal()], Stance(), None, BALANCING_JOINTS)
    _, _, left_sole = first.feet["left"]
    shift = np.array([0.02, 0.01, 0.0])
    anchors = {"left": np.asarray(left_sole) + shift}
    solved = SOLVER.solve(REST, [_hand_goal()], Stance(), None, BALANCING_JOINTS, anchors=anchors)
    assert solved.ok, solved.message
    pose = Pose(BODY, solved.q)
    for part in SOLE:  # the left foot where the anchors have it, not where REST has it
        moved = pose.point(f"left_{part}") - NEUTRAL.point(f"left_{part}")
        np.testing.assert_allclose(moved, shift, atol=1e-3)
    assert _sole_moved(pose, "right") < 1e-3  # the right foot, not anchored, stays where q has it
    np.testing.assert_allclose(solved.feet["left"][2], anchors["left"])


def test_no_parameter_changes_more_than_the_rate_even_for_a_far_goal() -> None:
    rate = np.full(len(REST), 0.01)
    far = PointGoal("right_hand", (0.9, -0.2, 1.3), name="far")
    solved = SOLVER.solve(REST, [far], Stance(), None, BALANCING_JOINTS, rate=rate)
    step = np.abs(solved.q - REST)
    assert step.max() <= 0.01 + 1e-9
    assert step.max() == pytest.approx(0.01, abs=1e-6)  # the goal did pull at the bound
    assert not solved.ok  # far from met in one frame
    # A start far from q (a guided seed) is held to the rate too, parameters no goal moves
    # included (a finger).
    finger = BODY.param_index["RightHandIndex2.flexion"]
    start = REST.copy()
    start[finger] += 0.5
    start[BODY.param_index["RightArm.flexion"]] += 0.5
    seeded = SOLVER.solve(REST, [far], Stance(), None, BALANCING_JOINTS, start=start, rate=rate)
    assert np.abs(seeded.q - REST).max() <= 0.01 + 1e-9
    assert seeded.q[finger] == pytest.approx(REST[finger] + 0.01)


def test_a_start_is_where_the_descent_begins_the_feet_stay_qs() -> None:
    start = REST.copy()
    start[BODY.param_index["Hips.x"]] += 0.02  # a seed with the feet off their places
    solved = SOLVER.solve(REST, [_hand_goal()], Stance(), None, BALANCING_JOINTS, start=start)
    assert solved.ok, solved.message
    pose = Pose(BODY, solved.q)
    for side in ("left", "right"):
        assert _sole_moved(pose, side) < 1e-3


def test_a_support_the_figure_cannot_be_over_is_no_standing_posture() -> None:
    ahead = ((0.8, -0.1), (1.0, -0.1), (1.0, 0.1), (0.8, 0.1))  # a metre ahead of the feet
    solved = SOLVER.solve(REST, [_hand_goal()], Stance(polygon=ahead), None, BALANCING_JOINTS)
    assert not solved.standing and not solved.ok
    assert "balance" in solved.placement.failed
    assert "balance" in solved.message


def test_feet_anchored_out_of_reach_in_one_frame_are_no_standing_posture() -> None:
    first = SOLVER.solve(REST, [_hand_goal()], Stance(), None, BALANCING_JOINTS)
    anchors = {side: np.asarray(s) + (0.3, 0.0, 0.0) for side, (_, _, s) in first.feet.items()}
    rate = np.full(len(REST), 0.01)
    solved = SOLVER.solve(
        REST, [_hand_goal()], Stance(), None, BALANCING_JOINTS, anchors=anchors, rate=rate
    )
    assert not solved.standing
    assert "feet fixed" in solved.placement.failed


def test_a_far_goal_missed_with_the_standing_constraints_kept_is_still_standing() -> None:
    far = PointGoal("right_hand", (1.4, -0.2, 0.1), name="far")
    solved = SOLVER.solve(REST, [far], Stance(), None, BALANCING_JOINTS)
    assert not solved.ok and solved.standing
    assert solved.placement.failed == ("far",)


def test_no_goals_return_the_start_unchanged() -> None:
    start = REST.copy()
    start[BODY.param_index["torso.flexion"]] += 0.2
    solved = SOLVER.solve(REST, [], Stance(), None, start=start)
    np.testing.assert_array_equal(solved.q, start)
    assert solved.q is not start
    assert solved.placement is None and solved.seconds == 0.0
    assert solved.ok and solved.standing and solved.message == ""
    plain = SOLVER.solve(REST, [], Stance(), None)
    np.testing.assert_array_equal(plain.q, REST)


def test_a_problem_that_cannot_be_posed_leaves_q_and_says_why() -> None:
    q = REST.copy()
    q[BODY.param_index["torso.flexion"]] += 0.1
    solved = SOLVER.solve(q, [PointGoal("nose", (0.0, 0.0, 1.0))], Stance(), None)
    np.testing.assert_array_equal(solved.q, q)
    assert not solved.ok and not solved.standing
    assert "nose" in solved.failure and solved.message == solved.failure


def _scene() -> Scene:
    """A block just in front of the right hand's goal: the hand is to go inside it."""
    hand = NEUTRAL.point("right_hand")
    block = box("block", "body", (0.1, 0.1, 0.1), (float(hand[0]) + 0.12, float(hand[1]), 0.8))
    return Scene((SceneObject("block", (block,), movable=False),))


def _field(scene: Scene):
    return scene_capsule_field(SceneGeometry(scene))


def test_every_capsule_keeps_clear_of_the_scene() -> None:
    field = _field(_scene())
    inside = PointGoal("right_hand", tuple(NEUTRAL.point("right_hand") + (0.12, 0.0, 0.0)))
    q = REST
    for _ in range(4):  # a few frames toward a goal inside the block
        solved = SOLVER.solve(q, [inside], Stance(), field, BALANCING_JOINTS)
        assert solved.standing, solved.message
        q = solved.q
    clearance, _ = least_clearance(Pose(BODY, q), field)
    assert clearance >= FRAME_CLEARANCE - 1e-3
    assert not solved.ok  # the goal is inside the block: not met


def test_a_stalled_frame_ends_early_near_its_goal_or_held_back_from_it() -> None:
    """A frame whose goal is a hair out of reach stops once its steps stall, its standing
    constraints met; a goal far out of reach only after :data:`HELD_BACK` slow steps, and
    no farther from it than the patient descent ends.
    """
    from posplan.solvers.descent import HELD_BACK, PATIENCE

    stalling, patient = FrameSolver(BODY, stall=0.05), FrameSolver(BODY, stall=0.0)
    reach = NEUTRAL.point("right_hand") + (1.5, 0.0, 0.3)
    near = NEUTRAL.point("right_hand") + (0.02, 0.0, 0.0)
    # Beyond the arm's reach with the feet fixed: the descent can only creep toward it.
    far_goal = PointGoal("right_hand", tuple(reach), name="reach")
    a = stalling.solve(REST, [far_goal], Stance(), None, BALANCING_JOINTS)
    b = patient.solve(REST, [far_goal], Stance(), None, BALANCING_JOINTS)
    assert a.standing and b.standing
    assert HELD_BACK < a.placement.iterations < b.placement.iterations
    gap_a = np.linalg.norm(Pose(BODY, a.q).point("right_hand") - reach)
    gap_b = np.linalg.norm(Pose(BODY, b.q).point("right_hand") - reach)
    assert gap_b > 0.1 and gap_a - gap_b < 0.005
    # A goal a tolerance or so out of reach of the rate bound: the stall ends it at once.
    rate = np.full(len(REST), 1e-3)
    goal = PointGoal("right_hand", tuple(near), name="reach", tolerance=0.01)
    c = stalling.solve(REST, [goal], Stance(), None, BALANCING_JOINTS, rate=rate)
    d = patient.solve(REST, [goal], Stance(), None, BALANCING_JOINTS, rate=rate)
    assert c.standing and d.standing
    assert not c.ok and not d.ok  # the rate bound holds the hand short of it
    assert c.placement.iterations < min(d.placement.iterations / 2, HELD_BACK + PATIENCE)
