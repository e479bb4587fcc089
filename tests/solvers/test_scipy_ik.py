"""The scipy-ik positioner: the §3.3 remedy, the foot-rooted chain, restarts (paper §3.2–3.3)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.benchmark_sets import local_minima_problems

from posplan.body import Pose, build_body
from posplan.solvers.active_kinematics import ActiveKinematics
from posplan.solvers.goals import Balance, FeetFixed, JointLimits, PointGoal
from posplan.solvers.potentials import Potentials
from posplan.solvers.problem import placement_problem
from posplan.solvers.remedy import MAJOR, allocate, remedied_force
from posplan.solvers.scipy_ik import ScipyIK

BODY = build_body()
problems = local_minima_problems.problems


def test_the_knee_serves_the_lowering_and_the_hip_the_bending() -> None:
    # The paper's example, forces over (ankle, knee, hip): bending wants the knee extended,
    # lowering wants it bent; bending has the hip as another major contributor.
    bending = np.array([0.3, -0.8, 1.0])
    lowering = np.array([0.4, 1.0, 0.0])
    mask, scale = allocate([bending, lowering])
    assert mask.tolist() == [[1, 0, 1], [1, 1, 1]]
    # Each force keeps its original magnitude.
    assert np.linalg.norm(bending * mask[0] * scale[0]) == pytest.approx(np.linalg.norm(bending))
    assert scale[1] == 1.0
    combined = remedied_force([bending, lowering])
    assert combined[1] > 0  # the knee now bends
    assert combined[2] > bending[2]  # the hip pulls harder on the bending's behalf


def test_forces_that_agree_are_left_alone() -> None:
    forces = [np.array([1.0, 0.5, 0.0]), np.array([0.2, 1.0, -0.1])]
    mask, scale = allocate(forces)
    # The third joint's components differ in sign, but −0.1 is below MAJOR of its force's
    # peak (1.0): a minor contributor, so no conflict.
    assert 0.1 < MAJOR
    assert mask.min() == 1.0 and scale.tolist() == [1.0, 1.0]


def test_a_force_with_a_single_major_contributor_keeps_it() -> None:
    mask, _ = allocate([np.array([0.0, -1.0, 0.0]), np.array([0.0, 1.0, 0.9])])
    assert mask[0, 1] == 1.0 and mask[1, 1] == 0.0


@pytest.fixture(scope="module")
def local_minimum_results() -> dict[bool, list[bool]]:
    out = {}
    for remedy in (False, True):
        solver = ScipyIK(remedy=remedy, restarts=0, polish=False)
        out[remedy] = [solver.solve(p).ok for p in problems(BODY, count=20)]
    return out


def test_plain_descent_stops_in_local_minima_of_the_bend_and_lower_set(local_minimum_results):
    plain = local_minimum_results[False]
    assert sum(plain) <= 0.8 * len(plain)


def test_the_remedy_solves_problems_plain_descent_cannot(local_minimum_results):
    plain, remedied = local_minimum_results[False], local_minimum_results[True]
    rescued = [i for i, (p, r) in enumerate(zip(plain, remedied)) if r and not p]
    assert len(rescued) >= 3
    assert sum(remedied) >= 0.85 * len(remedied)


def test_where_plain_descent_stops_the_knee_is_held_at_its_extension_limit() -> None:
    knee = BODY.param_index["LeftLeg.flexion"]
    plain = ScipyIK(remedy=False, restarts=0, polish=False)
    remedied = ScipyIK(remedy=True, restarts=0, polish=False)
    for problem in problems(BODY, count=20):
        stuck = plain.solve(problem)
        if stuck.ok:
            continue
        assert stuck.posture[knee] == pytest.approx(0.0, abs=1e-6)
        assert stuck.failed == ("lower the pelvis",)
        rescued = remedied.solve(problem)
        if rescued.ok:
            assert rescued.posture[knee] > np.radians(15)
            return
    pytest.fail("no problem of the set traps plain descent and is solved with the remedy")


def test_rooted_jacobians_match_finite_differences() -> None:
    problem = problems(BODY, count=1)[0]
    pot = Potentials(problem, rooted=True)
    assert pot.kin.root_foot == BODY.joint_index["LeftFoot"]
    rng = np.random.default_rng(2)
    x = problem.seed[list(problem.active)] + rng.normal(0, 0.05, len(problem.active))
    x = np.clip(x, problem.lower, problem.upper)

    def residuals(v: np.ndarray) -> np.ndarray:
        return np.concatenate([t.r for t in pot.evaluate(v)])

    J = np.vstack([t.J for t in pot.evaluate(x)])
    h = 1e-6
    numeric = np.column_stack(
        [(residuals(x + h * e) - residuals(x - h * e)) / (2 * h) for e in np.eye(len(x))]
    )
    assert np.max(np.abs(numeric - J)) < 1e-5


def test_rooted_at_the_left_foot_the_foot_does_not_move() -> None:
    problem = problems(BODY, count=1)[0]
    kin = ActiveKinematics(
        BODY,
        problem.active,
        problem.seed,
        [BODY.joint_index["Head"]],
        root_foot=BODY.joint_index["LeftFoot"],
    )
    before = kin.foot_pose
    x = problem.seed[list(problem.active)] + 0.2
    kin.update(np.clip(x, problem.lower, problem.upper))
    rot, pos = kin.frames[BODY.joint_index["LeftFoot"]]
    assert np.allclose(rot, before[0]) and np.allclose(pos, before[1])
    # The pelvis's parameters read back from the frames reproduce the same figure.
    q = problem.posture(x)
    q[:6] = kin.root_posture()
    pose = Pose(BODY, q, hands=False)
    assert np.allclose(
        pose.positions[BODY.joint_index["Head"]], kin.frames[BODY.joint_index["Head"]][1]
    )


def test_restarts_find_targets_a_single_descent_misses() -> None:
    rng = np.random.default_rng(11)
    problem0 = placement_problem(
        BODY, [PointGoal("left_hand", (0, 0, 1), pivot="shoulder")], [JointLimits()]
    )
    active = list(problem0.active)
    missed_once = 0
    for _ in range(40):
        q = BODY.neutral()
        q[active] = rng.uniform(BODY.lower[active], BODY.upper[active])
        target = tuple(Pose(BODY, q, hands=False).point("left_hand"))
        problem = placement_problem(
            BODY, [PointGoal("left_hand", target, pivot="shoulder")], [JointLimits()]
        )
        single = ScipyIK(restarts=0, polish=False).solve(problem)
        full = ScipyIK().solve(problem)
        assert full.ok, full.message
        missed_once += not single.ok
    assert missed_once >= 1


@pytest.mark.parametrize("rooted", [False, True])
def test_whole_body_potentials_match_finite_differences(rooted) -> None:
    # The centre of mass as a goal and in the balance rows, a hand goal, the fixed feet and,
    # rooted at the foot, the pelvis kept upright: every row's Jacobian against the numbers.
    problem = placement_problem(
        BODY,
        [
            PointGoal("com", (0.05, 0.02, 0.9), pivot="toes"),
            PointGoal("left_hand", (0.4, 0.2, 0.5), pivot="toes"),
        ],
        [FeetFixed(), Balance(), JointLimits()],
    )
    pot = Potentials(problem, rooted=rooted)
    rng = np.random.default_rng(1)
    x = np.clip(
        problem.seed[list(problem.active)] + rng.normal(0, 0.1, len(problem.active)),
        problem.lower,
        problem.upper,
    )

    def rows(v: np.ndarray) -> np.ndarray:
        return np.concatenate([t.g if t.g is not None else t.r for t in pot.evaluate(v)])

    J = np.vstack([t.G if t.G is not None else t.J for t in pot.evaluate(x)])
    h = 1e-6
    numeric = np.column_stack(
        [(rows(x + h * e) - rows(x - h * e)) / (2 * h) for e in np.eye(len(x))]
    )
    assert np.max(np.abs(numeric - J)) < 1e-6
