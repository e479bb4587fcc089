"""The active kinematics of a placement problem: its frames against the whole figure's, its
batched points and Jacobians against one point at a time and against finite differences
(paper §3.2–3.3).
"""

from __future__ import annotations

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.solvers.active_kinematics import ActiveKinematics

BODY = build_body()
ARM = ("LeftArm", "LeftForeArm", "LeftForeArmRoll", "LeftHand")
LEGS = ("Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot")
#: The joints read: both hands, both feet, the head.
READ = ("LeftHand", "RightHand", "LeftFoot", "RightFoot", "Head")


def kinematics(chains: tuple[str, ...], root_foot: str | None = None):
    """An ActiveKinematics over the parameters of ``chains``' joints, its posture ``x`` near
    a random one, and a function from active values to the full posture.
    """
    rng = np.random.default_rng(3)
    q = BODY.neutral() + np.where(np.arange(len(BODY.params)) < 3, 0.0, 0.1)
    joints = {BODY.joint_index[name] for name in chains}
    active = [
        i for i in range(len(BODY.params)) if BODY.dof_joint[BODY.dof_param == i][0] in joints
    ]
    read = [BODY.joint_index[name] for name in READ]
    foot = None if root_foot is None else BODY.joint_index[root_foot]
    kin = ActiveKinematics(BODY, active, q, read, root_foot=foot)
    x = q[active] + rng.normal(0.0, 0.2, len(active))

    def posture(v: np.ndarray) -> np.ndarray:
        full = q.copy()
        full[active] = v
        if foot is not None:
            kin.update(v)
            full[:6] = kin.root_posture()
        return full

    return kin, x, posture, read


@pytest.mark.parametrize(
    ("chains", "root"),
    [(ARM, None), (ARM + LEGS, None), (ARM + LEGS[1:], "LeftFoot")],
    ids=["arm", "whole body", "rooted"],
)
def test_frames_are_the_whole_figures(chains, root) -> None:
    kin, x, posture, read = kinematics(chains, root)
    kin.update(x)
    pose = Pose(BODY, posture(x), hands=False)
    for j in read:
        assert np.abs(kin.R[j] - pose.rotations[j]).max() < 1e-12
        assert np.abs(kin.P[j] - pose.positions[j]).max() < 1e-12
    assert set(kin.frames) >= set(read)


@pytest.mark.parametrize(
    ("chains", "root"),
    [(ARM, None), (ARM + LEGS, None), (ARM + LEGS[1:], "LeftFoot")],
    ids=["arm", "whole body", "rooted"],
)
def test_batched_jacobians_are_the_single_ones_and_the_numbers(chains, root) -> None:
    kin, x, _, read = kinematics(chains, root)
    rng = np.random.default_rng(4)
    joints = np.array(read * 2)
    offsets = rng.normal(0.0, 0.05, (len(joints), 3))
    grad = rng.normal(0.0, 1.0, (len(joints), 3))

    def points(v: np.ndarray) -> np.ndarray:
        kin.update(v)
        return kin.points(joints, offsets)

    X = points(x)
    batch = kin.point_jacobians(joints, X)
    single = np.array([kin.point_jacobian(j, p) for j, p in zip(joints, X)])
    assert batch.shape == (len(joints), 3, len(x))
    assert np.abs(batch - single).max() < 1e-12
    rows = kin.gradient_rows(joints, X, grad)
    assert np.abs(rows - np.einsum("mi,min->mn", grad, batch)).max() < 1e-12
    h = 1e-6
    numeric = np.stack(
        [(points(x + h * e) - points(x - h * e)) / (2 * h) for e in np.eye(len(x))], axis=-1
    )
    assert np.abs(numeric - batch).max() < 1e-6
    assert np.abs(numeric).max() > 0.1  # the posture moves these points
    kin.update(x)
    kin.want_jacobians = False
    assert not kin.point_jacobians(joints, X).any() and not kin.gradient_rows(joints, X, grad).any()


def test_the_centre_of_mass_and_a_direction_against_the_numbers() -> None:
    kin, x, _, read = kinematics(ARM + LEGS, None)
    head = BODY.joint_index["Head"]
    kin.update(x)
    c, J = kin.com()
    up = kin.rotation(head)[:, 2]
    Jd = kin.direction_jacobian(head, up)
    h = 1e-6
    cols, dcols = [], []
    for e in np.eye(len(x)):
        kin.update(x + h * e)
        hi, hi_up = kin.com()[0], kin.rotation(head)[:, 2].copy()
        kin.update(x - h * e)
        lo, lo_up = kin.com()[0], kin.rotation(head)[:, 2].copy()
        cols.append((hi - lo) / (2 * h))
        dcols.append((hi_up - lo_up) / (2 * h))
    assert np.abs(np.column_stack(cols) - J).max() < 1e-6
    assert np.abs(np.column_stack(dcols) - Jd).max() < 1e-6
    assert np.abs(J).max() > 0.01 and np.abs(Jd).max() > 0.1
