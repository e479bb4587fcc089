"""The figure (paper §2.1): proportions, masses, skeleton, spine coupling, names and chains."""

from __future__ import annotations

import math

import numpy as np
import pytest

from posplan.body import Body, BodyError, Pose, build_body
from posplan.body.ranges import THORACOLUMBAR_LEVELS, level_weights
from posplan.errors import PosplanError

STATURES = (1.50, 1.70, 1.90)
SEXES = ("male", "female")


@pytest.fixture(scope="module")
def body() -> Body:
    return build_body()


def sample(body: Body, rng: np.random.Generator) -> np.ndarray:
    """A posture drawn uniformly within the limits, the pelvis near its neutral position."""
    q = rng.uniform(body.lower, body.upper)
    q[:3] = body.neutral()[:3] + rng.normal(0.0, 0.05, 3)
    return q


# -- proportions and masses ------------------------------------------------------------------


@pytest.mark.parametrize("sex", SEXES)
@pytest.mark.parametrize("stature", STATURES)
def test_standing_height_is_the_stature(stature: float, sex: str) -> None:
    b = build_body(stature, sex=sex)
    pose = Pose(b, b.neutral())
    assert pose.point("head_top")[2] == pytest.approx(stature, rel=0.01)
    # No joint of the standing figure rises above the top of the head.
    assert pose.positions[:, 2].max() < pose.point("head_top")[2]


@pytest.mark.parametrize("sex", SEXES)
@pytest.mark.parametrize("stature", STATURES)
def test_arm_span_is_within_3_percent_of_stature(stature: float, sex: str) -> None:
    b = build_body(stature, sex=sex)
    q = b.neutral()
    for side in ("Left", "Right"):
        q[b.param_index[f"{side}Arm.abduction"]] = math.radians(90.0)
    pose = Pose(b, q)
    left, right = pose.point("left_fingertip"), pose.point("right_fingertip")
    # The arms are out sideways and level, and the span is fingertip to fingertip.
    assert left[1] > 0.4 * stature > -0.4 * stature > right[1]
    assert left[2] == pytest.approx(pose.point("left_shoulder")[2], abs=1e-9)
    assert np.linalg.norm(left - right) == pytest.approx(stature, rel=0.03)


@pytest.mark.parametrize("sex", SEXES)
@pytest.mark.parametrize("mass", (50.0, 85.5, 120.0))
def test_segment_masses_sum_to_the_body_mass(mass: float, sex: str) -> None:
    b = build_body(1.75, mass, sex)
    assert sum(s.mass for s in b.segments) == pytest.approx(mass, abs=1e-9)
    assert b.total_mass == pytest.approx(mass, abs=1e-9)
    assert all(s.mass > 0 for s in b.segments)


@pytest.mark.parametrize("sex", SEXES)
@pytest.mark.parametrize("stature", STATURES)
def test_centre_of_mass_height(stature: float, sex: str) -> None:
    b = build_body(stature, sex=sex)
    com = Pose(b, b.neutral()).com()
    assert 0.55 * stature <= com[2] <= 0.59 * stature
    # Standing symmetric: the centre of mass is on the midline, over the feet.
    assert com[1] == pytest.approx(0.0, abs=1e-9)
    assert abs(com[0]) < 0.02 * stature


def test_percentile_5_is_shorter_and_lighter_than_95() -> None:
    for sex in SEXES:
        small, tall = build_body(sex=sex, percentile=5), build_body(sex=sex, percentile=95)
        assert small.measures.stature < tall.measures.stature
        assert small.measures.mass < tall.measures.mass
        h_small = Pose(small, small.neutral()).point("head_top")[2]
        h_tall = Pose(tall, tall.neutral()).point("head_top")[2]
        assert h_small < h_tall


# -- skeleton --------------------------------------------------------------------------------


def test_joint_and_dof_counts(body: Body) -> None:
    without_hands = [j for j in body.joints if not j.hand]
    assert len(without_hands) == body.body_joints >= 36
    assert body.dof_count(hands=False) >= 88
    assert body.dof_count(hands=True) > body.dof_count(hands=False)
    assert len(body.joints) > body.body_joints


def test_joint_names_follow_animation_conventions(body: Body) -> None:
    names = {j.name for j in body.joints}
    for name in ("Hips", "Spine", "Neck", "Head"):
        assert name in names
    for side in ("Left", "Right"):
        for part in ("Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase"):
            assert f"{side}{part}" in names
    assert body.joints[0].name == "Hips" and body.joints[0].parent is None
    # Every parent comes before its children (the order BVH and glTF store).
    for i, p in enumerate(body.parent):
        assert p < i


def test_multi_vertebra_spine(body: Body) -> None:
    names = [j.name for j in body.joints]
    spine = [n for n in names if n.startswith("Spine")]
    assert len(spine) >= 17
    labels = {j.label for j in body.joints}
    assert {"L5-S1", "T1-T2"} <= labels


# -- the spine coupling ----------------------------------------------------------------------


def _flexion_dofs(body: Body) -> list[int]:
    return [d for d, dof in enumerate(body.dofs) if dof.param == "torso.flexion"]


def test_torso_flexion_spreads_over_the_vertebrae(body: Body) -> None:
    q = body.neutral()
    q[body.param_index["torso.flexion"]] = math.radians(40.0)
    theta = body.joint_angles(q)
    dofs = _flexion_dofs(body)
    assert len(dofs) == len(THORACOLUMBAR_LEVELS)
    assert all(body.joints[body.dof_joint[d]].name.startswith("Spine") for d in dofs)
    assert math.degrees(theta[dofs].sum()) == pytest.approx(40.0, abs=1e-9)
    # Each level takes its published share; the five lumbar levels take more than their
    # number (5 of 17) would give them, and L5-S1 the most.
    shares = theta[dofs] / theta[dofs].sum()
    expected = [w[0] for w in level_weights(THORACOLUMBAR_LEVELS)]
    assert shares == pytest.approx(expected, abs=1e-12)
    assert shares[:5].sum() > 5 / 17 + 0.1
    assert shares.argmax() == 0
    # The other degrees of freedom stay where the neutral posture has them.
    rest = np.setdiff1d(np.arange(len(body.dofs)), dofs)
    assert np.allclose(theta[rest], body.joint_angles(body.neutral())[rest])


def test_torso_flexion_tilts_the_neck_frame_forward_by_the_total(body: Body) -> None:
    q = body.neutral()
    q[body.param_index["torso.flexion"]] = math.radians(40.0)
    pose = Pose(body, q)
    up = pose.rotations[body.joint("Neck")] @ np.array([0.0, 0.0, 1.0])
    assert math.degrees(math.acos(up[2])) == pytest.approx(40.0, abs=1e-9)
    assert up[0] > 0  # flexion bends forward (+x)
    assert pose.point("head")[0] > Pose(body, body.neutral()).point("head")[0] + 0.2


# -- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"stature": 0.0}, "stature"),
        ({"stature": float("nan")}, "stature"),
        ({"mass": -1.0}, "mass"),
        ({"percentile": 150.0}, "percentile"),
        ({"sex": "x"}, "sex"),
    ],
)
def test_bad_measures_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(BodyError, match=rf"^{field}: expected") as info:
        build_body(**kwargs)
    assert isinstance(info.value, PosplanError)


@pytest.mark.parametrize(
    ("lookup", "bad", "hint"),
    [
        ("point", "left_hnd", "left_hand"),
        ("vector", "pelvis_vectr", "pelvis_vector"),
        ("joint", "LeftForArm", "LeftForeArm"),
    ],
)
def test_unknown_names_get_a_hint(body: Body, lookup: str, bad: str, hint: str) -> None:
    with pytest.raises(BodyError, match=rf"unknown .*'{bad}'; did you mean '{hint}'\?"):
        getattr(body, lookup)(bad)


def test_unknown_pivot_gets_a_hint(body: Body) -> None:
    with pytest.raises(BodyError, match=r"unknown pivot 'sholder'; did you mean 'shoulder'\?"):
        body.pivot_joint("sholder", body.joint("LeftHand"))


def test_unknown_point_through_the_pose(body: Body) -> None:
    with pytest.raises(BodyError, match=r"unknown control point 'left_hnd'"):
        Pose(body, body.neutral()).point("left_hnd")


# -- pivots and chains -----------------------------------------------------------------------


def _param_names(body: Body, params: list[int]) -> list[str]:
    return [body.params[k].name for k in params]


@pytest.mark.parametrize("side", ("Left", "Right"))
def test_hand_chain_from_the_shoulder_is_the_seven_arm_params(body: Body, side: str) -> None:
    hand = body.joint(f"{side}Hand")
    chain = body.chain(hand, body.pivot_joint("shoulder", hand))
    assert _param_names(body, chain) == [
        f"{side}Arm.flexion",
        f"{side}Arm.abduction",
        f"{side}Arm.medial_rotation",
        f"{side}ForeArm.flexion",
        f"{side}ForeArmRoll.pronation",
        f"{side}Hand.flexion",
        f"{side}Hand.radial_deviation",
    ]


def test_hand_chain_from_the_toes_runs_through_the_pelvis_and_both_legs(body: Body) -> None:
    hand = body.joint("LeftHand")
    names = set(_param_names(body, body.chain(hand, body.pivot_joint("toes", hand))))
    assert {f"Hips.{a}" for a in ("x", "y", "z", "yaw", "pitch", "roll")} <= names
    for side in ("Left", "Right"):
        assert {f"{side}UpLeg.flexion", f"{side}Leg.flexion", f"{side}Foot.dorsiflexion"} <= names
    assert "torso.flexion" in names and "LeftArm.flexion" in names
    assert not any(n.startswith("RightArm") or n.startswith("neck") for n in names)


def test_chain_params_are_exactly_those_that_move_the_part_from_the_pivot(body: Body) -> None:
    hand = body.joint("LeftHand")
    pivot = body.pivot_joint("shoulder", hand)
    chain = set(body.chain(hand, pivot))
    frame = int(body.parent[pivot])  # the pivot's own motion counts; its parent's does not

    def relative(q: np.ndarray) -> np.ndarray:
        pose = Pose(body, q, hands=False)
        d = pose.point("left_fingertip") - pose.positions[frame]
        return pose.rotations[frame].T @ d

    q = sample(body, np.random.default_rng(3))
    base = relative(q)
    for k in range(len(body.params)):
        dq = q.copy()
        dq[k] += 1e-3
        moved = np.linalg.norm(relative(dq) - base) > 1e-9
        assert moved == (k in chain), body.params[k].name


# -- limits ----------------------------------------------------------------------------------


def test_neutral_posture_is_within_limits(body: Body) -> None:
    assert body.within_limits(body.neutral())


def test_random_postures_within_limits(body: Body) -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        assert body.within_limits(sample(body, rng))
    q = body.neutral()
    q[body.param_index["LeftForeArm.flexion"]] = -0.1  # the elbow does not hyperextend
    assert not body.within_limits(q)


def test_arrays_are_read_only(body: Body) -> None:
    with pytest.raises(ValueError):
        body.coupling[0, 0] = 2.0
    with pytest.raises(ValueError):
        body.lower[0] = 0.0


def test_an_extreme_percentile_is_named_rather_than_the_measure_it_gives() -> None:
    with pytest.raises(BodyError, match=r"percentile: 1e-09 gives a mass of -9\.73 kilograms"):
        build_body(percentile=1e-9)
