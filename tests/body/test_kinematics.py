"""Forward kinematics: analytic Jacobians against finite differences, numeric against CasADi."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from posplan.body import Body, BodyError, Pose, build_body
from posplan.body.kinematics import BATCH_FROM, NUMPY, WalkLayout, walk
from posplan.body.symbolic import CASADI, SymbolicKinematics, symbolic_kinematics

SEEDS = (0, 1, 2, 3)
POINTS = ("left_hand", "right_fingertip", "head", "eyes", "left_toes", "right_heel", "waist")
FIXED_VECTORS = ("view_vector", "left_palm_vector", "right_foot_vector", "forward_vector")
BETWEEN_VECTORS = ("pelvis_vector", "torso_vector")
STEP = 1e-6


@pytest.fixture(scope="module")
def body() -> Body:
    return build_body()


@pytest.fixture(scope="module")
def sk(body: Body) -> SymbolicKinematics:
    return symbolic_kinematics(body)


def sample(body: Body, rng: np.random.Generator) -> np.ndarray:
    """A posture drawn uniformly within the limits, the pelvis near its neutral position."""
    q = rng.uniform(body.lower, body.upper)
    q[:3] = body.neutral()[:3] + rng.normal(0.0, 0.05, 3)
    return q


def central_difference(f, q: np.ndarray) -> np.ndarray:
    """∂f/∂q by central differences, one column per parameter."""
    cols = []
    for k in range(len(q)):
        hi, lo = q.copy(), q.copy()
        hi[k] += STEP
        lo[k] -= STEP
        cols.append((f(hi) - f(lo)) / (2.0 * STEP))
    return np.stack(cols, axis=-1)


def assert_close(analytic: np.ndarray, numeric: np.ndarray, rel: float = 1e-6) -> None:
    scale = max(1.0, float(np.abs(numeric).max()))
    assert np.abs(analytic - numeric).max() <= rel * scale


# -- the numeric kinematics ------------------------------------------------------------------


def test_neutral_posture_stands_on_the_ground(body: Body) -> None:
    pose = Pose(body, body.neutral())
    for side in ("left", "right"):
        for part in ("foot", "heel", "toes"):
            assert pose.point(f"{side}_{part}")[2] == pytest.approx(0.0, abs=1e-12)
    assert pose.positions[:, 2].min() >= -1e-12  # nothing below the floor
    # Every joint frame is parallel to the world's in the neutral posture.
    assert np.allclose(pose.rotations, np.eye(3), atol=1e-12)
    assert np.allclose(pose.positions, body.neutral_positions, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_jacobians_match_finite_differences(body: Body, seed: int) -> None:
    q = sample(body, np.random.default_rng(seed))
    pose = Pose(body, q)

    def features(x: np.ndarray) -> np.ndarray:
        p = Pose(body, x, hands=False)
        return np.concatenate(
            [
                *(p.point(n) for n in POINTS),
                *(p.vector(n) for n in FIXED_VECTORS + BETWEEN_VECTORS),
                p.com(),
            ]
        )

    numeric = central_difference(features, q)
    analytic = np.vstack(
        [
            *(pose.point_jacobian(n) for n in POINTS),
            *(pose.vector_jacobian(n) for n in FIXED_VECTORS + BETWEEN_VECTORS),
            pose.com_jacobian(),
        ]
    )
    assert analytic.shape == numeric.shape == (3 * (len(POINTS) + 7), len(body.params))
    assert_close(analytic, numeric)
    # The posture moves these features: the comparison is not between two zero matrices.
    assert np.abs(numeric).max() > 0.5


def test_jacobian_of_a_param_subset_is_the_columns(body: Body) -> None:
    q = sample(body, np.random.default_rng(11))
    pose = Pose(body, q)
    params = body.chain(body.joint("LeftHand"), body.joint("LeftArm"))
    assert np.array_equal(
        pose.point_jacobian("left_hand", params), pose.point_jacobian("left_hand")[:, params]
    )
    assert np.array_equal(
        pose.vector_jacobian("pelvis_vector", params),
        pose.vector_jacobian("pelvis_vector")[:, params],
    )
    assert np.array_equal(pose.com_jacobian(params), pose.com_jacobian()[:, params])


def test_vectors_are_unit(body: Body) -> None:
    pose = Pose(body, sample(body, np.random.default_rng(5)))
    for name in body.vectors:
        assert np.linalg.norm(pose.vector(name)) == pytest.approx(1.0, abs=1e-12)


class JointByJoint:
    """numpy's arithmetic, but not :class:`~posplan.body.kinematics.NumpyOps`: :func:`walk`
    then visits the joints one by one, the definition the arrays must reproduce.
    """

    def __getattr__(self, name: str):
        return getattr(NUMPY, name)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_walk_on_arrays_is_the_joint_by_joint_walk(body: Body, seed: int) -> None:
    theta = body.coupling @ sample(body, np.random.default_rng(seed))
    joints = range(len(body.joints))
    frames, axes = walk(body, theta, NUMPY, joints)
    one_by_one, axes_one_by_one = walk(body, theta, JointByJoint(), joints)
    assert len(joints) >= BATCH_FROM
    for j in joints:
        assert np.abs(frames[j][0] - one_by_one[j][0]).max() < 1e-13
        assert np.abs(frames[j][1] - one_by_one[j][1]).max() < 1e-13
    assert sorted(axes) == sorted(axes_one_by_one) == list(range(len(body.dofs)))
    for d, (axis, anchor) in axes.items():
        assert np.abs(axis - axes_one_by_one[d][0]).max() < 1e-13
        if body.dof_is_rotation[d]:  # a translation's anchor is any point on its line
            assert np.abs(anchor - axes_one_by_one[d][1]).max() < 1e-13


def test_the_walk_on_arrays_goes_on_from_known_frames(body: Body) -> None:
    theta = body.coupling @ sample(body, np.random.default_rng(7))
    every, every_axis = walk(body, theta, NUMPY, range(len(body.joints)))
    # The left arm and its fingers, from the shoulder's frame.
    shoulder = body.joint_index["LeftShoulder"]
    arm = tuple(j for j in range(len(body.joints)) if shoulder in body.ancestors[j] - {j})
    assert len(arm) >= BATCH_FROM
    frames, axes = walk(body, theta, NUMPY, arm, {shoulder: every[shoulder]})
    for j in arm:
        assert np.abs(frames[j][0] - every[j][0]).max() < 1e-13
        assert np.abs(frames[j][1] - every[j][1]).max() < 1e-13
    for d, (axis, _) in axes.items():
        assert np.abs(axis - every_axis[d][0]).max() < 1e-13
    # Only the degrees of freedom asked for, in that order.
    wanted = tuple(sorted(axes)[::-3])
    rot, pos, some, _ = WalkLayout(body, arm, (shoulder,), wanted).frames(
        theta, every[shoulder][0][None], every[shoulder][1][None]
    )
    assert np.abs(some - np.array([axes[d][0] for d in wanted])).max() < 1e-15


def test_the_walk_on_arrays_names_a_joint_it_cannot_reach(body: Body) -> None:
    hand = body.joint_index["LeftHand"]
    with pytest.raises(ValueError, match=f"joint {hand}'s parent"):
        WalkLayout(body, (hand,))  # its parent neither walked before it nor known
    with pytest.raises(ValueError, match="parent"):
        WalkLayout(body, (hand, body.parent[hand]))  # walked, but after it


# -- numeric against symbolic ----------------------------------------------------------------


def test_casadi_rotation_matches_numpy_for_any_axis() -> None:
    # The skeleton's axes are all axis-aligned; the general Rodrigues formula must hold too.
    rng = np.random.default_rng(4)
    angle = ca.SX.sym("a")
    for _ in range(5):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        value = rng.uniform(-3.0, 3.0)
        r = ca.Function("r", [angle], [CASADI.rotation(axis, angle)])
        assert np.abs(np.array(r(value)) - NUMPY.rotation(axis, value)).max() < 1e-14


@pytest.mark.parametrize("seed", SEEDS)
def test_numeric_and_symbolic_kinematics_agree(
    body: Body, sk: SymbolicKinematics, seed: int
) -> None:
    q = sample(body, np.random.default_rng(100 + seed))
    pose = Pose(body, q)
    points, vectors = sorted(body.points), sorted(body.vectors)

    value, jac = sk.jacobian_function("points", points)(q)
    assert np.abs(np.array(value) - np.array([pose.point(n) for n in points]).T).max() < 1e-9
    assert np.abs(np.array(jac) - np.vstack([pose.point_jacobian(n) for n in points])).max() < 1e-9

    value, jac = sk.jacobian_function("vectors", vectors)(q)
    assert np.abs(np.array(value) - np.array([pose.vector(n) for n in vectors]).T).max() < 1e-9
    assert (
        np.abs(np.array(jac) - np.vstack([pose.vector_jacobian(n) for n in vectors])).max() < 1e-9
    )

    value, jac = sk.jacobian_function("com")(q)
    assert np.abs(np.array(value).ravel() - pose.com()).max() < 1e-9
    assert np.abs(np.array(jac) - pose.com_jacobian()).max() < 1e-9
    assert np.abs(np.array(sk.points_function(["com"])(q)).ravel() - pose.com()).max() < 1e-9


def test_symbolic_jacobian_over_active_params(body: Body, sk: SymbolicKinematics) -> None:
    q = sample(body, np.random.default_rng(21))
    active = body.chain(body.joint("RightHand"), body.pivot_joint("toes", body.joint("RightHand")))
    _, jac = sk.jacobian_function("points", ["right_hand", "head"], active)(q)
    pose = Pose(body, q)
    expected = np.vstack(
        [pose.point_jacobian("right_hand", active), pose.point_jacobian("head", active)]
    )
    assert np.array(jac).shape == (6, len(active))
    assert np.abs(np.array(jac) - expected).max() < 1e-9


def test_assembled_posture_through_a_compiled_function(body: Body, sk: SymbolicKinematics) -> None:
    # How an NLP over a few parameters uses the kinematics: x for the active ones, a
    # parameter p for the whole posture, one compiled function called on both.
    q = sample(body, np.random.default_rng(31))
    active = body.chain(body.joint("LeftHand"), body.joint("LeftArm"))
    x, p = ca.MX.sym("x", len(active)), ca.MX.sym("p", len(body.params))
    hand = sk.points_function(["left_hand"])(sk.assemble(active, x, p))
    f = ca.Function("f", [x, p], [hand, ca.jacobian(hand, x)])
    moved = q.copy()
    moved[active] += 0.1
    value, jac = f(moved[active], q)
    pose = Pose(body, moved)
    assert np.abs(np.array(value).ravel() - pose.point("left_hand")).max() < 1e-9
    assert np.abs(np.array(jac) - pose.point_jacobian("left_hand", active)).max() < 1e-9


def test_restricted_expressions_hold_the_other_params(body: Body, sk: SymbolicKinematics) -> None:
    q = sample(body, np.random.default_rng(41))
    active = [body.param_index["torso.flexion"], body.param_index["LeftLeg.flexion"]]
    x, substitute = sk.restricted(active, q)
    com = substitute(sk.com_expr())
    assert ca.depends_on(com, x) and not ca.depends_on(com, sk.q)
    f = ca.Function("f", [x], [com, ca.jacobian(com, x)])
    moved = q.copy()
    moved[active] = [0.3, 0.8]
    value, jac = f(moved[active])
    pose = Pose(body, moved)
    assert np.abs(np.array(value).ravel() - pose.com()).max() < 1e-9
    assert np.abs(np.array(jac) - pose.com_jacobian(active)).max() < 1e-9


def test_symbolic_kinematics_is_built_once_per_body(body: Body, sk: SymbolicKinematics) -> None:
    assert symbolic_kinematics(body) is sk
    assert sk.points_function(["left_hand"]) is sk.points_function(["left_hand"])
    assert sk.jacobian_function("com") is sk.jacobian_function("com")
    other = build_body(1.6, sex="female")
    assert symbolic_kinematics(other) is not sk
    q = other.neutral()
    head = np.array(symbolic_kinematics(other).points_function(["head_top"])(q)).ravel()
    assert head[2] == pytest.approx(1.6, abs=1e-9)


def test_symbolic_bad_names_and_kinds(body: Body, sk: SymbolicKinematics) -> None:
    with pytest.raises(BodyError, match=r"unknown control point 'left_hnd'; did you mean"):
        sk.point_expr("left_hnd")
    with pytest.raises(BodyError, match=r"unknown control vector 'view'"):
        sk.vector_expr("view")
    with pytest.raises(BodyError, match=r"^kind: expected one of points, vectors, com"):
        sk.function("angles", ["left_hand"])
    with pytest.raises(BodyError, match=r"^active: parameter index 999"):
        sk.jacobian_function("points", ["left_hand"], [999])
    with pytest.raises(BodyError, match=r"^q_fixed: expected 86 values"):
        sk.restricted([0], np.zeros(3))
