"""The figure's capsules and mesh (posplan.body.geometry)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from posplan.body import Pose, build_body
from posplan.body.anthropometry import SHOULDER_HALF_WIDTH
from posplan.body.control import head_radius_of
from posplan.body.geometry import Capsule, capsules, mesh, world_capsules


@pytest.fixture(scope="module")
def body():
    return build_body()


@pytest.fixture(scope="module")
def neutral(body):
    return Pose(body, body.neutral())


def by_name(body) -> dict[str, Capsule]:
    return {c.name: c for c in capsules(body)}


def test_every_segment_has_a_capsule_and_names_are_unique(body):
    caps = capsules(body)
    names = [c.name for c in caps]
    assert len(names) == len(set(names))
    for required in (
        "head",
        "neck",
        "trunk_Hips",
        "trunk_Spine16",
        "left_thigh",
        "right_shank",
        "left_upper_arm",
        "right_forearm",
        "left_hand",
        "right_foot",
        "left_toes",
        "left_clavicle",
        "right_index3",
        "left_thumb1",
    ):
        assert required in names
    # One trunk capsule per vertebral segment, the pelvis included.
    assert sum(n.startswith("trunk_") for n in names) == 18
    # 5 fingers × 3 phalanges per hand.
    assert sum(body.joints[c.joint].hand for c in caps) == 30
    assert capsules(body) is caps  # computed once per body


def test_radii_are_plausible_from_the_anthropometry(body):
    caps = by_name(body)
    m = body.measures
    thigh = caps["left_thigh"]
    assert 0.05 < thigh.radius < 0.10
    assert thigh.radius == pytest.approx(m.radius_for("thigh", thigh.length))
    assert 0.03 < caps["left_upper_arm"].radius < caps["left_thigh"].radius
    assert caps["left_forearm"].radius < caps["left_upper_arm"].radius
    assert caps["left_index1"].radius < caps["left_hand"].radius < caps["left_forearm"].radius
    assert caps["head"].radius == pytest.approx(head_radius_of(body))
    assert caps["head"].a == caps["head"].b
    for name in ("trunk_Hips", "trunk_Spine8", "trunk_Spine16"):
        c = caps[name]
        # Horizontal, across the body; half the trunk depth between 8 and 16 cm.
        assert c.a[0] == c.b[0] and c.a[2] == c.b[2] and c.b[1] > c.a[1]
        assert 0.08 < c.radius < 0.16
        width = c.b[1] - c.a[1] + 2 * c.radius
        assert m.height("chest_width") - 1e-9 <= width <= m.height("hip_width") + 1e-9


def test_radii_scale_with_the_mass(body):
    heavy = by_name(build_body(mass=120.0))
    light = by_name(build_body(mass=55.0))
    assert (
        heavy["left_thigh"].radius > by_name(body)["left_thigh"].radius > light["left_thigh"].radius
    )
    assert heavy["trunk_Spine3"].radius > light["trunk_Spine3"].radius


def test_the_mesh_spans_the_stature_and_the_shoulders(body, neutral):
    shape = mesh(neutral)
    assert isinstance(shape, trimesh.Trimesh)
    assert len(shape.faces) > 1000 and np.isfinite(shape.vertices).all()
    lo, hi = shape.bounds
    stature = body.measures.stature
    assert abs((hi[2] - lo[2]) - stature) < 0.01 * stature
    assert lo[2] == pytest.approx(0.0, abs=1e-3)
    # The widest part is the upper arms hanging from the shoulder joint centres.
    arm = by_name(body)["left_upper_arm"].radius
    expected = 2 * (SHOULDER_HALF_WIDTH * stature + arm)
    assert hi[1] - lo[1] == pytest.approx(expected, abs=2e-3)
    assert hi[1] == pytest.approx(-lo[1], abs=1e-9)  # left-right symmetric


def test_feet_rest_on_the_ground(body, neutral):
    a, b, r = world_capsules(neutral)
    names = [c.name for c in capsules(body)]
    bottoms = np.minimum(a[:, 2], b[:, 2]) - r
    for side in ("left", "right"):
        for part in ("foot", "toes"):
            assert bottoms[names.index(f"{side}_{part}")] == pytest.approx(0.0, abs=1e-12)
    assert bottoms.min() == pytest.approx(0.0, abs=1e-12)  # nothing goes below the ground
    tops = np.maximum(a[:, 2], b[:, 2]) + r
    assert tops.max() == pytest.approx(body.measures.stature, abs=1e-9)


def test_world_capsules_move_with_the_posture(body, neutral):
    a0, b0, r0 = world_capsules(neutral)
    assert a0.shape == b0.shape == (len(capsules(body)), 3) and r0.shape == (len(a0),)
    q = body.neutral()
    q[body.param_index["LeftArm.flexion"]] = np.pi / 2  # the left arm straight forward
    q[body.param_index["Hips.x"]] = 0.5
    a1, b1, r1 = world_capsules(Pose(body, q))
    names = [c.name for c in capsules(body)]
    arm = names.index("left_upper_arm")
    shoulder = Pose(body, q).point("left_shoulder")
    assert a1[arm] == pytest.approx(shoulder)
    # Flexed 90°: the elbow is in front of the shoulder, at its height.
    assert b1[arm][0] - a1[arm][0] == pytest.approx(body.measures.length("upper_arm"))
    assert b1[arm][2] == pytest.approx(a1[arm][2])
    # Every capsule keeps its length and radius; the right leg only translates.
    assert np.allclose(np.linalg.norm(b1 - a1, axis=1), np.linalg.norm(b0 - a0, axis=1))
    assert np.array_equal(r1, r0)
    leg = names.index("right_shank")
    assert a1[leg] - a0[leg] == pytest.approx([0.5, 0.0, 0.0])


def test_world_capsules_without_the_hands_leave_out_the_fingers(body):
    a, _, r = world_capsules(Pose(body, body.neutral(), hands=False))
    assert len(a) == len(r) == len(capsules(body)) - 30
    full, _, _ = world_capsules(Pose(body, body.neutral()))
    assert np.allclose(a, full[: len(a)])


def test_capsule_arrays_are_read_only(body, neutral):
    a, _, r = world_capsules(neutral)
    a[0, 0] = 99.0  # the caller's copy
    r[0] = 99.0
    again, _, r_again = world_capsules(neutral)
    assert again[0, 0] != 99.0 and r_again[0] != 99.0
