"""What is particular to the ``casadi-nlp`` backend: one compiled NLP per problem shape, goals
as equalities, clearance through a signed-distance callback, regions, the fixed feet and
balance as constraints, silence, restarts and its error messages. The registry's conformance
suite covers what every backend must do.
"""

from __future__ import annotations

from math import radians

import numpy as np
import pytest

from posplan.body import Body, Pose, build_body
from posplan.solvers.casadi_model import nlp_cache
from posplan.solvers.casadi_nlp import CasadiNLP
from posplan.solvers.goals import (
    Balance,
    Clearance,
    FeetFixed,
    JointLimits,
    PointGoal,
    ProblemError,
    VectorGoal,
)
from posplan.solvers.problem import placement_problem
from posplan.solvers.registry import positioner
from posplan.world.regions import Box, HalfSpace, Region

ARM = [JointLimits()]
WHOLE = (FeetFixed(), Balance(), JointLimits())


@pytest.fixture(scope="module")
def body() -> Body:
    return build_body()


def posed(body: Body, **degrees: float) -> Pose:
    """The neutral posture with some parameters set [deg]."""
    q = body.neutral()
    for name, value in degrees.items():
        q[body.param_index[name.replace("__", ".")]] = radians(value)
    return Pose(body, q, hands=False)


def reach(body: Body) -> np.ndarray:
    """A surely reachable left-hand target [m]: where a slightly raised arm puts the hand."""
    return posed(body, LeftArm__flexion=60, LeftForeArm__flexion=45).point("left_hand")


def sphere(centre: np.ndarray, radius: float):
    """A sphere's exact signed distance [m] and its gradient."""

    def distance(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = points - centre
        n = np.linalg.norm(d, axis=1)
        return n - radius, d / n[:, None]

    return distance


def arm_goal(target: np.ndarray) -> PointGoal:
    return PointGoal("left_hand", tuple(map(float, target)), pivot="shoulder")


def test_one_compilation_serves_every_problem_of_a_shape() -> None:
    body = build_body()  # a fresh body: its cache starts empty
    solver = CasadiNLP()
    target = reach(body)
    first = solver.solve(placement_problem(body, [arm_goal(target)], ARM))
    seed = posed(body, LeftArm__abduction=20, torso__flexion=10).q
    moved = placement_problem(body, [arm_goal(target + [0.05, -0.05, 0.1])], ARM, seed=seed)
    second = solver.solve(moved)
    assert first.ok and second.ok
    assert np.linalg.norm(second.pose().point("left_hand") - moved.goals[0].target) < 1e-3
    assert nlp_cache(body).builds == 1
    ceiling = Region("ceiling", "left_hand", HalfSpace((0, 0, 1), 2.0))
    solver.solve(placement_problem(body, [arm_goal(target)], [*ARM, ceiling]))
    assert nlp_cache(body).builds == 2
    assert len(nlp_cache(body).entries) == 2


def test_goals_as_equalities_reach_points_and_vectors_exactly(body: Body) -> None:
    solver = CasadiNLP(goals_as="equalities")
    target = reach(body)
    problem = placement_problem(
        body,
        [
            PointGoal("left_hand", tuple(target), pivot="toes"),
            VectorGoal("left_palm_vector", (0.0, 0.0, -1.0), pivot="toes"),
        ],
        WHOLE,
    )
    result = solver.solve(problem)
    assert result.ok, result.message
    assert result.residuals["left_hand"] < 1e-6
    assert result.residuals["left_palm_vector"] < 1e-6
    assert result.residuals["feet fixed"] < 1e-6


def test_unreachable_equalities_fail_naming_only_the_goal(body: Body) -> None:
    result = CasadiNLP(goals_as="equalities", restarts=1).solve(
        placement_problem(body, [PointGoal("left_hand", (2.5, 0.2, 1.0), pivot="toes")], WHOLE)
    )
    assert result.failed == ("left_hand",)
    assert result.residuals["feet fixed"] < 1e-6
    assert result.residuals["balance"] > -1e-6


def test_clearance_moves_the_elbow_out_of_a_sphere_while_the_hand_reaches_past_it(
    body: Body,
) -> None:
    solver = CasadiNLP()
    target = reach(body)
    free = solver.solve(placement_problem(body, [arm_goal(target)], ARM))
    elbow = free.pose().point("left_elbow")
    ball = Clearance(
        "ball", sphere(elbow, 0.06), ("left_elbow", "left_wrist"), (0.0, 0.0), margin=0.01
    )
    result = solver.solve(placement_problem(body, [arm_goal(target)], [*ARM, ball]))
    assert result.ok, result.message
    pose = result.pose()
    assert np.linalg.norm(pose.point("left_hand") - target) < 1e-3
    for name in ("left_elbow", "left_wrist"):
        assert np.linalg.norm(pose.point(name) - elbow) >= 0.07 - 1e-4


def test_a_target_inside_a_sphere_leaves_the_hand_on_its_surface(body: Body) -> None:
    target = reach(body)
    centre = target + [0.04, 0.0, 0.0]
    ball = Clearance("ball", sphere(centre, 0.05), ("left_hand",))
    result = CasadiNLP(restarts=1).solve(placement_problem(body, [arm_goal(target)], [*ARM, ball]))
    assert result.failed == ("left_hand",)
    assert np.linalg.norm(result.pose().point("left_hand") - centre) >= 0.05 - 1e-4
    assert result.residuals["left_hand"] == pytest.approx(0.01, abs=1e-3)


def test_a_ceiling_stops_the_hand_below_it(body: Body) -> None:
    target = reach(body)
    ceiling = Region("ceiling", "left_hand", HalfSpace((0, 0, 2), 2 * (target[2] - 0.1)))
    result = CasadiNLP(restarts=1).solve(
        placement_problem(body, [arm_goal(target)], [*ARM, ceiling])
    )
    assert result.failed == ("left_hand",)
    assert result.pose().point("left_hand")[2] <= target[2] - 0.1 + 1e-4
    assert result.residuals["left_hand"] == pytest.approx(0.1, abs=1e-3)


def test_a_floor_half_space_kept_outside_is_respected(body: Body) -> None:
    target = reach(body)
    below = Region("shelf", "left_hand", HalfSpace((0, 0, 1), target[2] + 0.05), keep="outside")
    result = CasadiNLP(restarts=1).solve(placement_problem(body, [arm_goal(target)], [*ARM, below]))
    assert result.failed == ("left_hand",)
    assert result.pose().point("left_hand")[2] >= target[2] + 0.05 - 1e-4


def test_a_box_kept_outside_pushes_the_hand_through_a_face(body: Body) -> None:
    target = reach(body)
    box = Region(
        "box", "left_hand", Box(tuple(target - 0.05), tuple(target + 0.05)), keep="outside"
    )
    result = CasadiNLP(restarts=1).solve(placement_problem(body, [arm_goal(target)], [*ARM, box]))
    assert result.failed == ("left_hand",)
    hand = result.pose().point("left_hand")
    outside_by = np.max(np.concatenate([target - 0.05 - hand, hand - target - 0.05]))
    assert outside_by >= -1e-4
    assert result.residuals["left_hand"] == pytest.approx(0.05, abs=2e-3)


def test_a_box_kept_inside_holds_the_hand(body: Body) -> None:
    target = reach(body)
    box = Region(
        "tray", "left_hand", Box(tuple(target - [0.0, 0.1, 0.1]), tuple(target + [0.1, 0.1, 0.1]))
    )
    solver = CasadiNLP(restarts=1)
    inside = solver.solve(placement_problem(body, [arm_goal(target + [0.02, 0, 0])], [*ARM, box]))
    assert inside.ok, inside.message
    short = solver.solve(placement_problem(body, [arm_goal(target - [0.05, 0, 0])], [*ARM, box]))
    assert short.failed == ("left_hand",)
    assert short.pose().point("left_hand")[0] >= target[0] - 1e-4
    assert short.residuals["left_hand"] == pytest.approx(0.05, abs=1e-3)


@pytest.mark.parametrize(
    ("target", "margin"),
    [
        ((0.42, 0.15, 0.5), 0.01),  # at the knee, in front
        ((0.65, 0.15, 0.1), 0.1),  # on the floor, far ahead: the margin binds
    ],
)
def test_whole_body_reach_keeps_the_feet_and_the_balance(
    body: Body, target: tuple[float, float, float], margin: float
) -> None:
    problem = placement_problem(
        body,
        [PointGoal("left_hand", target, pivot="toes")],
        (FeetFixed(), Balance(margin=margin), JointLimits()),
    )
    result = CasadiNLP().solve(problem)
    assert result.ok, result.message
    pose = result.pose()
    for joint, offsets, targets in problem.feet.values():
        for offset, sole in zip(offsets, targets):
            assert np.linalg.norm(pose.local_point(joint, offset) - sole) < 1e-6
    assert result.residuals["balance"] >= margin - 1e-6
    assert body.within_limits(result.posture)


def test_restarts_free_a_target_the_joint_limits_trap(body: Body) -> None:
    # Behind the shoulder's frontal plane and overhead: from the hanging arm IPOPT stops on
    # a joint limit far from it; a scattered start reaches it.
    problem = placement_problem(body, [arm_goal(np.array([-0.267, 0.04, 1.895]))], ARM)
    single = CasadiNLP(restarts=0).solve(problem)
    several = CasadiNLP(restarts=5, seed=0).solve(problem)
    assert single.restarts == 0 and several.ok, several.message
    assert not single.ok
    assert several.restarts >= 1


def test_an_iteration_limit_returns_a_judged_failure(body: Body) -> None:
    problem = placement_problem(body, [arm_goal(reach(body))], ARM)
    result = CasadiNLP(max_iterations=1, restarts=0).solve(problem)
    assert result.failed == ("left_hand",)
    assert result.residuals["left_hand"] > 1e-3
    assert result.iterations == 1


def test_it_prints_nothing(capfd: pytest.CaptureFixture[str]) -> None:
    body = build_body()  # compiles afresh inside the test
    target = reach(body)
    solver = CasadiNLP(restarts=1)
    ball = Clearance("ball", sphere(target, 0.05), ("left_hand",))
    solver.solve(placement_problem(body, [arm_goal(target)], [*ARM, ball]))
    solver.solve(placement_problem(body, [PointGoal("left_hand", (3.0, 0.0, 0.0))], WHOLE))
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_the_registry_makes_it_and_it_is_available() -> None:
    assert CasadiNLP.unavailable() is None
    solver = positioner("casadi-nlp", goals_as="equalities", restarts=2)
    assert isinstance(solver, CasadiNLP) and solver.restarts == 2


def test_a_bad_goal_mode_is_named() -> None:
    with pytest.raises(
        ProblemError, match="goals_as: expected one of objectives, equalities, got 'penalties'"
    ):
        CasadiNLP(goals_as="penalties")


def test_a_distance_callback_of_the_wrong_shape_is_named(body: Body) -> None:
    def flat(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(len(points) + 1), np.zeros((len(points), 3))

    wall = Clearance("wall", flat, ("left_hand",))
    with pytest.raises(
        ProblemError,
        match=r"constraint 'wall': the distance callback must "
        r"return distances \(1,\)",
    ):
        CasadiNLP().solve(placement_problem(body, [arm_goal(reach(body))], [*ARM, wall]))


def test_a_distance_callback_that_raises_mid_solve_is_named(
    body: Body, capfd: pytest.CaptureFixture[str]
) -> None:
    calls = []

    def fragile(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        calls.append(1)
        if len(calls) > 1:  # the check at the seed passes; the solve does not
            raise ValueError("mesh not loaded")
        return np.ones(len(points)), np.tile([1.0, 0.0, 0.0], (len(points), 1))

    wall = Clearance("wall", fragile, ("left_hand",))
    with pytest.raises(
        ProblemError,
        match="constraint 'wall': the distance callback raised ValueError: mesh not loaded",
    ):
        CasadiNLP().solve(placement_problem(body, [arm_goal(reach(body))], [*ARM, wall]))
    assert capfd.readouterr() == ("", "")


def test_a_half_space_without_a_normal_is_named(body: Body) -> None:
    nothing = Region("nothing", "left_hand", HalfSpace((0, 0, 0), 1.0))
    with pytest.raises(
        ProblemError, match="constraint 'nothing': the half-space normal must not be zero"
    ):
        CasadiNLP().solve(placement_problem(body, [arm_goal(reach(body))], [*ARM, nothing]))
