"""One conformance suite for every registered positioner backend (paper §3.2; STYLE.md habit 7).

Each backend solves the same PlacementProblem objects; the physics of the answer is checked
independently of the backend's own verdict: the hand where it was asked to be, the feet where
they were, the centre of mass over the support polygon, every parameter within its limits.
"""

from __future__ import annotations

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.body.balance import margin, support_polygon
from posplan.solvers.goals import Balance, FeetFixed, JointLimits, PointGoal, VectorGoal
from posplan.solvers.problem import placement_problem
from posplan.solvers.registry import positioner, solver_infos
from posplan.world.regions import Box, HalfSpace, Region

BACKENDS = [info.name for info in solver_infos() if info.available]
BODY = build_body()
NEUTRAL = Pose(BODY, BODY.neutral(), hands=False)
SHOULDER = NEUTRAL.point("left_shoulder")


def test_both_builtin_backends_take_part() -> None:
    assert {"scipy-ik", "casadi-nlp"} <= set(BACKENDS)


def reachable_by_posture(**angles_deg: float) -> tuple[float, float, float]:
    """The left hand's position in a posture given by parameter angles [deg]: surely
    reachable, since a posture puts it there.
    """
    q = BODY.neutral()
    for name, value in angles_deg.items():
        q[BODY.param_index[name.replace("__", ".")]] = np.radians(value)
    return tuple(Pose(BODY, q, hands=False).point("left_hand"))


#: Whole-body targets: on the floor, at the knee, at the shoulder and overhead.
WHOLE_BODY_TARGETS = {
    "floor": (0.40, 0.20, 0.05),
    "knee": (0.45, 0.25, 0.45),
    "shoulder": (0.45, 0.30, 1.40),
    "overhead": (0.15, 0.25, 2.05),
    "torso bent": reachable_by_posture(
        torso__flexion=40, LeftArm__flexion=70, LeftForeArm__flexion=30
    ),
}


def check_physics(problem, placement) -> None:
    q = placement.posture
    pose = Pose(BODY, q, hands=False)
    active = list(problem.active)
    assert np.all(q[active] >= problem.lower - 1e-9)
    assert np.all(q[active] <= problem.upper + 1e-9)
    for joint, offsets, targets in problem.feet.values():
        moved = [np.linalg.norm(pose.local_point(joint, o) - t) for o, t in zip(offsets, targets)]
        assert max(moved) < 1e-3
    if problem.balance is not None:
        assert margin(pose.com(), support_polygon(NEUTRAL)) >= -1e-6


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("where", sorted(WHOLE_BODY_TARGETS))
def test_reachable_hand_target_is_reached_with_feet_fixed_and_balance(backend, where) -> None:
    target = WHOLE_BODY_TARGETS[where]
    problem = placement_problem(BODY, [PointGoal("left_hand", target, pivot="toes")])
    placement = positioner(backend).solve(problem)
    assert placement.ok, placement.message
    hand = Pose(BODY, placement.posture, hands=False).point("left_hand")
    assert np.linalg.norm(hand - np.array(target)) < 1e-3
    check_physics(problem, placement)
    assert set(placement.residuals) == {"left_hand", "feet fixed", "balance", "joint limits"}


@pytest.mark.parametrize("backend", BACKENDS)
def test_arm_targets_with_the_shoulder_as_pivot(backend) -> None:
    rng = np.random.default_rng(7)
    problem0 = placement_problem(
        BODY, [PointGoal("left_hand", (0, 0, 1), pivot="shoulder")], [JointLimits()]
    )
    active = list(problem0.active)
    assert len(active) == 7
    solver = positioner(backend)
    for _ in range(8):
        q = BODY.neutral()
        q[active] = rng.uniform(BODY.lower[active], BODY.upper[active])
        target = tuple(Pose(BODY, q, hands=False).point("left_hand"))
        problem = placement_problem(
            BODY, [PointGoal("left_hand", target, pivot="shoulder")], [JointLimits()]
        )
        placement = solver.solve(problem)
        assert placement.ok, placement.message
        moved = np.flatnonzero(placement.posture != BODY.neutral())
        assert set(moved) <= set(active)
        check_physics(problem, placement)


@pytest.mark.parametrize("backend", BACKENDS)
def test_unreachable_target_fails_naming_the_hand_goal(backend) -> None:
    target = tuple(SHOULDER + (1.2, 0.0, 0.0))
    problem = placement_problem(
        BODY, [PointGoal("left_hand", target, pivot="shoulder")], [JointLimits()]
    )
    placement = positioner(backend).solve(problem)
    assert not placement.ok
    assert placement.failed == ("left_hand",)
    # The best residual: the arm stretched towards the target, about 1.2 m − arm reach away.
    reach = np.linalg.norm(NEUTRAL.point("left_hand") - SHOULDER)
    assert placement.residuals["left_hand"] == pytest.approx(1.2 - reach, abs=0.02)
    assert "left_hand" in placement.message
    check_physics(problem, placement)


@pytest.mark.parametrize("backend", BACKENDS)
def test_target_inside_a_forbidden_region_fails_naming_the_region(backend) -> None:
    target = reachable_by_posture(LeftArm__flexion=60, LeftForeArm__flexion=40)
    box = Box(tuple(np.subtract(target, 0.05)), tuple(np.add(target, 0.05)))
    problem = placement_problem(
        BODY,
        [PointGoal("left_hand", target, pivot="shoulder")],
        [JointLimits(), Region("keep out of the box", "left_hand", box, keep="outside")],
    )
    placement = positioner(backend).solve(problem)
    assert not placement.ok
    # Either the hand stays out and the goal fails against the region, or it goes in and
    # the region itself is what failed: both name the region.
    assert "keep out of the box" in placement.failed + placement.blocking
    assert "keep out of the box" in placement.message
    hand = Pose(BODY, placement.posture, hands=False).point("left_hand")
    distance_in = np.min(np.concatenate([hand - box.lower, np.array(box.upper) - hand]))
    if "keep out of the box" not in placement.failed:
        assert distance_in <= 1e-4


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_ceiling_region_is_respected_on_the_way_to_a_reachable_target(backend) -> None:
    target = (0.45, 0.25, 0.45)
    ceiling = Region("under the table top", "left_hand", HalfSpace((0, 0, 1), 0.60))
    problem = placement_problem(
        BODY,
        [PointGoal("left_hand", target, pivot="toes")],
        [FeetFixed(), Balance(), JointLimits(), ceiling],
    )
    placement = positioner(backend).solve(problem)
    assert placement.ok, placement.message
    assert Pose(BODY, placement.posture, hands=False).point("left_hand")[2] <= 0.60 + 1e-4
    check_physics(problem, placement)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_same_problem_gives_the_same_posture(backend) -> None:
    problem = placement_problem(BODY, [PointGoal("left_hand", (0.4, 0.2, 0.3), pivot="toes")])
    first = positioner(backend).solve(problem)
    second = positioner(backend).solve(problem)
    assert np.array_equal(first.posture, second.posture)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_loose_vector_goal_is_met_within_its_angle(backend) -> None:
    # 30° of tolerance: met as an angle, not as the chord between the unit vectors.
    tilt = 0.526
    direction = (np.sin(tilt), 0.0, np.cos(tilt))
    problem = placement_problem(
        BODY,
        [VectorGoal("head_vector", direction, pivot="neck", tolerance=np.radians(30))],
        [JointLimits()],
    )
    placement = positioner(backend).solve(problem)
    assert placement.ok, placement.message
    assert placement.residuals["head_vector"] <= np.radians(30)
