"""Building a PlacementProblem: pivots select chains, bad input is named (paper §3.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from posplan.body import build_body
from posplan.solvers.problem import (
    Balance,
    Box,
    FeetFixed,
    JointLimits,
    PointGoal,
    ProblemError,
    Region,
    VectorGoal,
    placement_problem,
)

BODY = build_body()


def names(problem) -> set[str]:
    return {BODY.params[i].name for i in problem.active}


def test_the_shoulder_pivot_moves_the_seven_arm_parameters() -> None:
    problem = placement_problem(
        BODY, [PointGoal("left_hand", (0.3, 0.3, 1.0), pivot="shoulder")], [JointLimits()]
    )
    assert names(problem) == {
        "LeftArm.flexion",
        "LeftArm.abduction",
        "LeftArm.medial_rotation",
        "LeftForeArm.flexion",
        "LeftForeArmRoll.pronation",
        "LeftHand.flexion",
        "LeftHand.radial_deviation",
    }
    assert problem.feet == {} and problem.support is None


def test_the_toes_pivot_moves_the_pelvis_both_legs_the_torso_and_the_arm() -> None:
    problem = placement_problem(BODY, [PointGoal("left_hand", (0.4, 0.2, 0.3), pivot="toes")])
    chosen = names(problem)
    assert {
        "Hips.x",
        "Hips.pitch",
        "torso.flexion",
        "LeftShoulder.elevation",
        "RightLeg.flexion",
        "LeftFoot.dorsiflexion",
    } <= chosen
    assert not any(n.startswith(("RightArm", "neck", "LeftToeBase")) for n in chosen)
    assert set(problem.feet) == {"left", "right"}
    assert problem.polygon is not None and len(problem.polygon) == 4


def test_comfortable_limits_bound_the_active_parameters() -> None:
    problem = placement_problem(
        BODY,
        [PointGoal("left_hand", (0.3, 0.3, 1.0), pivot="shoulder")],
        [JointLimits(comfortable=True)],
    )
    elbow = list(problem.active).index(BODY.param_index["LeftForeArm.flexion"])
    assert problem.lower[elbow] == pytest.approx(math.radians(60))
    # The seed is clipped into them.
    assert problem.seed[BODY.param_index["LeftForeArm.flexion"]] == pytest.approx(math.radians(60))


def test_problem_arrays_are_read_only() -> None:
    problem = placement_problem(BODY, [PointGoal("pelvis", (0, 0, 0.8))])
    with pytest.raises(ValueError):
        problem.seed[0] = 1.0


@pytest.mark.parametrize(
    ("goal", "message"),
    [
        (
            PointGoal("left_hnad", (0, 0, 1)),
            "goal 1 (left_hnad): unknown control point 'left_hnad'; did you mean 'left_hand'?",
        ),
        (
            PointGoal("left_hand", (0, math.nan, 1)),
            "goal 1 (left_hand): target must be three finite numbers",
        ),
        (
            PointGoal("left_hand", (0, 0, 1), pivot="elbw"),
            "goal 1 (left_hand): unknown pivot 'elbw'",
        ),
        (PointGoal("left_hand", (0, 0, 1), weight=0), "weight must be a positive number"),
        (VectorGoal("view_vector", (0, 0, 0)), "direction must not be the zero vector"),
        (VectorGoal("veiw_vector", (1, 0, 0)), "did you mean 'view_vector'?"),
    ],
)
def test_bad_goals_are_named(goal, message) -> None:
    with pytest.raises(ProblemError) as err:
        placement_problem(BODY, [goal])
    assert message in str(err.value)


def test_bad_constraints_and_active_sets_are_named() -> None:
    goal = PointGoal("left_hand", (0.3, 0.3, 1.0))
    with pytest.raises(ProblemError, match="constraint 'box': unknown control point 'nose'"):
        placement_problem(BODY, [goal], [Region("box", "nose", Box((0, 0, 0), (1, 1, 1)))])
    with pytest.raises(ProblemError, match="lower corner exceeds its upper"):
        placement_problem(BODY, [goal], [Region("box", "left_hand", Box((1, 0, 0), (0, 1, 1)))])
    with pytest.raises(ProblemError, match="'LeftElbow' is neither a posture parameter"):
        placement_problem(BODY, [goal], [JointLimits()], active=["LeftElbow"])
    with pytest.raises(ProblemError, match="at least one goal"):
        placement_problem(BODY, [])
    with pytest.raises(ProblemError, match="seed: expected 86 finite"):
        placement_problem(BODY, [goal], seed=np.full(86, np.nan))


def test_balance_needs_a_foot_on_the_ground() -> None:
    seed = BODY.neutral()
    seed[BODY.param_index["Hips.z"]] += 0.5
    with pytest.raises(ProblemError, match="no foot of the seed posture stands on the ground"):
        placement_problem(
            BODY, [PointGoal("left_hand", (0.3, 0.3, 1.5))], [FeetFixed(), Balance()], seed=seed
        )


@pytest.mark.parametrize(
    ("goal", "pivot", "count"),
    [
        (PointGoal("left_hand", (0.3, 0.3, 1.0)), "shoulder", 7),  # Table 1: hand, shoulder
        (PointGoal("pelvis", (0.0, 0.0, 0.8)), "toes", 20),  # pelvis, toes
        (PointGoal("right_foot", (0.1, -0.1, 0.0)), "left_toes", 20),  # right foot, left toes
        (VectorGoal("view_vector", (1.0, 0.0, -0.3)), "waist", 6),  # head and eyes, waist
        (VectorGoal("left_palm_vector", (0.0, 1.0, 0.0)), "shoulder", 7),  # Table 2
    ],
)
def test_goals_move_about_the_pivots_of_tables_1_and_2_by_default(goal, pivot, count) -> None:
    problem = placement_problem(BODY, [goal], [JointLimits()])
    assert goal.pivot_name == pivot
    assert len(problem.active) == count
