"""Forward kinematics restricted to what one placement problem moves (paper §3.2).

A positioner evaluates the same few control points hundreds of times while only the active
parameters change. :class:`ActiveKinematics` runs :func:`~posplan.body.kinematics.walk` once
over every joint the problem needs, keeps the frames of the joints that no active parameter
moves, and from then on walks only the moving joints, so that a 7-DOF arm costs seven rotations
rather than the whole figure's ninety.

Rooted at a foot (``root_foot``), it is the paper's formulation (§3.3: "the figure is modeled
as a branched joint chain typically rooted at one of the feet"): that foot stays exactly where
the base posture puts it, the pelvis's six parameters are no longer free but follow from the
leg's joints, and a degree of freedom on the path from the foot to the pelvis turns the rest of
the body the other way about its axis (∂x/∂θ = −a × (x − c) for the points it carries).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from posplan.body import Body
from posplan.body.kinematics import NUMPY, walk


class ActiveKinematics:
    """Positions and Jacobians (with respect to the ``active`` parameters) of points fixed in
    the frames of ``joints``, for postures that differ from ``base`` only in those parameters.
    """

    def __init__(
        self,
        body: Body,
        active: Sequence[int],
        base: np.ndarray,
        joints: Iterable[int],
        root_foot: int | None = None,
    ) -> None:
        self.body = body
        self.active = np.array(active, dtype=int)
        self.base = np.array(base, dtype=float)
        self.root_foot = root_foot
        needed: set[int] = set()
        for j in (*joints, *(() if root_foot is None else (root_foot,))):
            needed |= body.ancestors[j]
        is_active = np.isin(body.dof_param, self.active)
        if root_foot is not None:
            is_active &= body.dof_joint != 0  # the pelvis follows from the support leg
            base_frames, _ = walk(body, body.coupling @ self.base, NUMPY, sorted(needed))
            self.foot_pose = base_frames[root_foot]
            self.path = body.ancestors[root_foot] - {0}
            self._leg_order = sorted(body.ancestors[root_foot])
            self._root_dofs = np.flatnonzero(body.dof_joint == 0)
        moving_joints = set(body.dof_joint[is_active].tolist())
        moved_by = {j for j in needed if body.ancestors[j] & moving_joints}
        if root_foot is not None and moving_joints & self.path:
            moved_by = set(needed)  # the support leg moves the pelvis and all above it
        self.static = _static_frames(body, self.base, frozenset(needed - moved_by))
        self.moving = sorted(moved_by)
        self._above_root = [j for j in self.moving if j != 0]
        self.active_dofs = np.flatnonzero(is_active)
        self._coupling = body.coupling[self.active_dofs][:, self.active]
        self._per_joint: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.frames: dict[int, tuple[np.ndarray, np.ndarray]] = dict(self.static)
        self.axes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._last: bytes | None = None
        self._theta_base = body.coupling @ self.base
        self._coupling_all = np.ascontiguousarray(body.coupling[:, self.active])
        self._base_active = self.base[self.active]
        #: When false, Jacobians come back as zeros: a trial step only needs the residuals.
        self.want_jacobians = True
        self._com_weights: np.ndarray | None = None
        self._zeros = np.zeros((3, len(self.active)))
        self._zeros.setflags(write=False)

    def update(self, x: np.ndarray) -> None:
        """Recompute the moving joints' frames for active parameter values ``x``."""
        key = x.tobytes()
        if key == self._last:
            return
        self._last = key
        theta = self._theta_base + self._coupling_all @ (x - self._base_active)
        if self.root_foot is None or self.static:
            self.frames, self.axes = walk(self.body, theta, NUMPY, self.moving, self.static)
            self._gather()
            return
        # Walk the support leg from a pelvis at the origin to find where the pelvis must be
        # for the foot to land on its fixed pose, T = T_foot · T_rel⁻¹; then walk the figure
        # from there.
        theta[self._root_dofs] = 0.0
        leg, _ = walk(self.body, theta, NUMPY, self._leg_order)
        foot_rot, foot_pos = self.foot_pose
        rel_rot, rel_pos = leg[self.root_foot]
        rot = foot_rot @ rel_rot.T
        root = {0: (rot, foot_pos - rot @ rel_pos)}
        self.frames, self.axes = walk(self.body, theta, NUMPY, self._above_root, root)
        self._gather()

    def _gather(self) -> None:
        """The active degrees of freedom's world axes and anchors as two arrays."""
        # A degree of freedom that moves none of the problem's points is never walked.
        pairs = [self.axes.get(d, _UNUSED) for d in self.active_dofs]
        if pairs:
            # Stored as columns (3 × dofs), so that a Jacobian is one product away.
            both = np.array(pairs)
            self._axis_cols = both[:, 0].T
            self._anchor_cols = both[:, 1].T

    def root_posture(self) -> np.ndarray:
        """The pelvis's six parameters (x, y, z [m], yaw, pitch, roll [rad]) of the frames
        last computed: R = R_z(yaw) R_y(pitch) R_x(roll).
        """
        rot, pos = self.frames[0]
        pitch = float(np.arcsin(np.clip(-rot[2, 0], -1.0, 1.0)))
        yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
        roll = float(np.arctan2(rot[2, 1], rot[2, 2]))
        return np.array([*pos, yaw, pitch, roll])

    def point(self, joint: int, offset: np.ndarray) -> np.ndarray:
        rot, pos = self.frames[joint]
        return pos + rot @ offset

    def rotation(self, joint: int) -> np.ndarray:
        return self.frames[joint][0]

    def _dofs_of(self, joint: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The active degrees of freedom that move a point on ``joint`` (as rows of the
        active list), their coupling rows, the sign of their effect (−1 on the support leg's
        path) and whether each is a rotation.
        """
        cached = self._per_joint.get(joint)
        if cached is None:
            above = self.body.ancestors[joint]
            rows, signs = [], []
            for k, d in enumerate(self.active_dofs):
                owner = int(self.body.dof_joint[d])
                if self.root_foot is not None and owner in self.path:
                    if owner not in above:
                        rows.append(k)
                        signs.append(-1.0)
                elif owner in above:
                    rows.append(k)
                    signs.append(1.0)
            idx = np.array(rows, dtype=int)
            rotation = self.body.dof_is_rotation[self.active_dofs[idx]]
            # The sign folds into the coupling rows; all rows taken need no index at all.
            every = len(idx) == len(self.active_dofs)
            cached = (
                slice(None) if every else idx,
                self._coupling[idx] * np.array(signs)[:, None],
                True if rotation.all() else rotation,
                len(idx),
            )
            self._per_joint[joint] = cached
        return cached

    def point_jacobian(self, joint: int, x: np.ndarray) -> np.ndarray:
        """∂x/∂q_active of world point ``x`` fixed in ``joint``'s frame (3 × n)."""
        if not self.want_jacobians:
            return self._zeros
        rows, coupling, rotation, count = self._dofs_of(joint)
        if count == 0:
            return np.zeros((3, len(self.active)))
        axes = self._axis_cols[:, rows]
        moment = _cross_cols(axes, x[:, None] - self._anchor_cols[:, rows])
        cols = moment if rotation is True else np.where(rotation, moment, axes)
        return cols @ coupling

    def direction_jacobian(self, joint: int, v: np.ndarray) -> np.ndarray:
        """∂v/∂q_active of a world direction ``v`` fixed in ``joint``'s frame (3 × n)."""
        if not self.want_jacobians:
            return self._zeros
        rows, coupling, rotation, count = self._dofs_of(joint)
        if count == 0:
            return np.zeros((3, len(self.active)))
        cols = _cross_cols(self._axis_cols[:, rows], v[:, None]) * rotation
        return cols @ coupling

    def com(self) -> tuple[np.ndarray, np.ndarray]:
        """The whole-body centre of mass [m] and its Jacobian (3 × n), all segments at once:
        ∂c/∂θ_k = a_k × (Σ_s w_sk x_s − W_k c_k) with w_sk = ±m_s/M for the segments that
        degree of freedom k moves (and W_k = Σ_s w_sk).
        """
        body = self.body
        if self._com_weights is None:
            self._com_setup()
        joints, offsets, masses = self._com_segments
        rots = np.array([self.frames[j][0] for j in joints])
        poss = np.array([self.frames[j][1] for j in joints])
        points = poss + np.einsum("sij,sj->si", rots, offsets)
        c = masses @ points / body.total_mass
        if not self.want_jacobians:
            return c, self._zeros
        w = self._com_weights  # segments × active dofs
        pulled = (w.T @ points).T  # 3 × dofs
        total = w.sum(axis=0)
        moment = _cross_cols(self._axis_cols, pulled - total * self._anchor_cols)
        cols = np.where(self._com_rotation, moment, self._axis_cols * total)
        return c, cols @ self._coupling

    def _com_setup(self) -> None:
        body = self.body
        segments = body.segments
        joints = [s.joint for s in segments]
        self._com_segments = (
            joints,
            np.array([s.com for s in segments]),
            np.array([s.mass for s in segments]),
        )
        w = np.zeros((len(segments), len(self.active_dofs)))
        for i, seg in enumerate(segments):
            rows, _, _, _ = self._dofs_of(seg.joint)
            signs = self._signs_of(seg.joint)
            idx = np.arange(len(self.active_dofs))[rows]
            w[i, idx] = seg.mass / body.total_mass * signs
        self._com_weights = w
        self._com_rotation = body.dof_is_rotation[self.active_dofs][None, :]

    def _signs_of(self, joint: int) -> np.ndarray:
        above = self.body.ancestors[joint]
        out = []
        for d in self.active_dofs:
            owner = int(self.body.dof_joint[d])
            if self.root_foot is not None and owner in self.path:
                if owner not in above:
                    out.append(-1.0)
            elif owner in above:
                out.append(1.0)
        return np.array(out)


_UNUSED = (np.zeros(3), np.zeros(3))


def _cross_cols(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Column-wise a × b for (3, k) arrays, b possibly (3, 1) (numpy's cross is slow on
    small arrays).
    """
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def _static_frames(
    body: Body, base: np.ndarray, joints: frozenset[int]
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """The frames of ``joints`` (closed under ancestors) in posture ``base``; the last few
    are remembered per body, since a planner poses many problems from the same seed.
    """
    cache: dict = body.__dict__.setdefault("_static_frames", {})
    key = (joints, base.tobytes())
    found = cache.get(key)
    if found is None:
        frames, _ = walk(body, body.coupling @ base, NUMPY, sorted(joints))
        found = frames
        if len(cache) >= 64:
            cache.pop(next(iter(cache)))
        cache[key] = found
    return found
