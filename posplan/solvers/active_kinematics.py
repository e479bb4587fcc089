"""Forward kinematics restricted to what one placement problem moves (paper §3.2).

A positioner evaluates the same few control points hundreds of times while only the active
parameters change. :class:`ActiveKinematics` computes once the frames of the joints that no
active parameter moves, and from then on walks only the moving joints, all of them at once
(:class:`~posplan.body.kinematics.WalkLayout`), so that a 7-DOF arm costs seven rotations
rather than the whole figure's ninety. What depends on the problem's shape alone (the walks'
index arrays, which active degree of freedom moves which joint) is kept per body and shared
by the problems of that shape, such as one execution's frames.

Rooted at a foot (``root_foot``), it is the paper's formulation (§3.3: "the figure is modeled
as a branched joint chain typically rooted at one of the feet"): that foot stays exactly where
the base posture puts it, the pelvis's six parameters are no longer free but follow from the
leg's joints, and a degree of freedom on the path from the foot to the pelvis turns the rest of
the body the other way about its axis (∂x/∂θ = −a × (x − c) for the points it carries).

Jacobians: for a rotation k about world axis a_k through c_k, ∂x/∂θ_k = s_jk a_k × (x − c_k),
for a translation s_jk a_k, where s_jk is +1 when k moves joint j's frame, −1 when it turns
the rest of the body about the support leg, 0 otherwise; then ∂/∂q = ∂/∂θ · B (the coupling).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from posplan.body import Body
from posplan.body.kinematics import NUMPY, walk, walk_layout


class _Shape:
    """What an :class:`ActiveKinematics` needs of a problem's shape alone (its active
    parameters, the joints it reads, its root), computed once per body and shape.
    """

    def __init__(
        self, body: Body, active: tuple[int, ...], needed: frozenset[int], root_foot: int | None
    ) -> None:
        is_active = np.isin(body.dof_param, np.array(active, dtype=int))
        self.path: frozenset[int] = frozenset()
        if root_foot is not None:
            is_active &= body.dof_joint != 0  # the pelvis follows from the support leg
            self.path = body.ancestors[root_foot] - {0}
            self.leg = walk_layout(body, tuple(sorted(body.ancestors[root_foot])))
            self.foot_row = self.leg.joints.index(root_foot)
            self.root_dofs = np.flatnonzero(body.dof_joint == 0)
        moving_joints = set(body.dof_joint[is_active].tolist())
        moved_by = {j for j in needed if body.ancestors[j] & moving_joints}
        if root_foot is not None and moving_joints & self.path:
            moved_by = set(needed)  # the support leg moves the pelvis and all above it
        self.static = tuple(sorted(needed - moved_by))
        self.moving = tuple(sorted(moved_by))
        self.active_dofs = np.flatnonzero(is_active)
        self.coupling = body.coupling[self.active_dofs][:, list(active)]
        self.coupling_all = np.ascontiguousarray(body.coupling[:, list(active)])
        self.rotation = body.dof_is_rotation[self.active_dofs]
        rooted = root_foot is not None and not self.static
        walked = tuple(j for j in self.moving if j != 0) if rooted else self.moving
        outside = {int(body.parent[j]) for j in walked} - set(walked) - {-1}
        self.known = tuple(sorted(outside))
        # The walk returns the axes of the active degrees of freedom it walks (one it does
        # not moves none of the problem's points, and keeps a zero axis).
        owned = set(body.dof_joint[self.active_dofs].tolist()) & set(walked)
        self.walked_dofs = np.flatnonzero(np.isin(body.dof_joint[self.active_dofs], list(owned)))
        dofs = tuple(self.active_dofs[self.walked_dofs].tolist())
        self.layout = walk_layout(body, walked, self.known, dofs)
        self.walked = np.array(walked, dtype=int)
        self.all_walked = len(dofs) == len(self.active_dofs)
        self.signs = np.zeros((len(body.joints), len(self.active_dofs)))
        owners = body.dof_joint[self.active_dofs]
        for j in needed:
            above = body.ancestors[j]
            for k, owner in enumerate(owners.tolist()):
                if owner in self.path:
                    self.signs[j, k] = 0.0 if owner in above else -1.0
                elif owner in above:
                    self.signs[j, k] = 1.0
        segments = body.segments
        self.com_joints = np.array([s.joint for s in segments], dtype=int)
        self.com_offsets = np.array([s.com for s in segments])
        self.com_masses = np.array([s.mass for s in segments])
        # Segments × active dofs: ±m_s/M where the degree of freedom moves the segment.
        self.com_weights = (
            self.signs[self.com_joints] * (self.com_masses / body.total_mass)[:, None]
        )
        self.com_total = self.com_weights.sum(axis=0)
        self._signed: dict[int, np.ndarray] = {}

    def signed_coupling(self, joint: int) -> np.ndarray:
        """The coupling rows (active dofs × parameters) times their signs for ``joint``."""
        found = self._signed.get(joint)
        if found is None:
            found = self._signed[joint] = self.signs[joint][:, None] * self.coupling
        return found


def _shape(
    body: Body, active: tuple[int, ...], needed: frozenset[int], root_foot: int | None
) -> _Shape:
    cache: dict = body.__dict__.setdefault("_active_shapes", {})
    key = (active, needed, root_foot)
    found = cache.get(key)
    if found is None:
        if len(cache) >= 64:
            cache.pop(next(iter(cache)))
        found = cache[key] = _Shape(body, active, needed, root_foot)
    return found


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
        shape = self._shape = _shape(
            body, tuple(self.active.tolist()), frozenset(needed), root_foot
        )
        self._theta_base = body.coupling @ self.base
        self.static = shape.static
        self.moving = list(shape.moving)
        self.active_dofs = shape.active_dofs
        # Every joint's world rotation and origin [m]; the rows of the joints the problem
        # reads are kept current.
        self.R = np.zeros((len(body.joints), 3, 3))
        self.P = np.zeros((len(body.joints), 3))
        if root_foot is not None:
            base_frames, _ = walk(body, self._theta_base, NUMPY, sorted(needed))
            self.foot_pose = base_frames[root_foot]
        if shape.static:
            frames = _static_frames(body, self.base, frozenset(shape.static))
            for j in shape.static:
                self.R[j], self.P[j] = frames[j]
        self._known = (self.R[list(shape.known)], self.P[list(shape.known)])
        self._readable = sorted(needed)
        self._last: bytes | None = None
        self._base_active = self.base[self.active]
        #: When false, Jacobians come back as zeros: a trial step only needs the residuals.
        self.want_jacobians = True
        self._zeros = np.zeros((3, len(self.active)))
        self._zeros.setflags(write=False)
        self._axes = np.zeros((len(self.active_dofs), 3))
        self._anchors = np.zeros((len(self.active_dofs), 3))
        self._basis: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def frames(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """Joint → (world rotation, world origin [m]) of the joints the problem reads."""
        return {j: (self.R[j], self.P[j]) for j in self._readable}

    def update(self, x: np.ndarray) -> None:
        """Recompute the moving joints' frames for active parameter values ``x``."""
        key = x.tobytes()
        if key == self._last:
            return
        self._last = key
        shape = self._shape
        theta = self._theta_base + shape.coupling_all @ (x - self._base_active)
        known = self._known
        if self.root_foot is not None and not shape.static:
            # Walk the support leg from a pelvis at the origin to find where the pelvis must
            # be for the foot to land on its fixed pose, T = T_foot · T_rel⁻¹; then walk the
            # figure from there.
            theta[shape.root_dofs] = 0.0
            rots, poss, _, _ = shape.leg.frames(theta)
            foot_rot, foot_pos = self.foot_pose
            rel_rot, rel_pos = rots[shape.foot_row], poss[shape.foot_row]
            rot = foot_rot @ rel_rot.T
            self.R[0], self.P[0] = rot, foot_pos - rot @ rel_pos
            known = (self.R[None, 0], self.P[None, 0])
        rot, pos, axes, anchors = shape.layout.frames(theta, *known)
        self.R[shape.walked], self.P[shape.walked] = rot, pos
        # The active degrees of freedom's world axes and anchors (dofs × 3); one not walked
        # keeps zeros.
        if shape.all_walked:
            self._axes, self._anchors = axes, anchors
        else:
            self._axes[shape.walked_dofs], self._anchors[shape.walked_dofs] = axes, anchors
        self._basis = None

    def _columns(self) -> tuple[np.ndarray, np.ndarray]:
        """The Jacobian columns ∂x/∂θ_k of a world point x as an affine map of x,
        S_k x + e_k: for a rotation S_k = [a_k]ₓ and e_k = −a_k × c_k (so a_k × (x − c_k)),
        for a translation S_k = 0 and e_k = a_k; (dofs, 3, 3) and (dofs, 3), once per posture.
        """
        if self._basis is None:
            rotation = self._shape.rotation[:, None]
            skew = ((self._axes * rotation) @ _SKEW).reshape(-1, 3, 3)
            shift = self._axes * ~rotation - np.einsum("kij,kj->ki", skew, self._anchors)
            self._basis = (skew, shift)
        return self._basis

    def root_posture(self) -> np.ndarray:
        """The pelvis's six parameters (x, y, z [m], yaw, pitch, roll [rad]) of the frames
        last computed: R = R_z(yaw) R_y(pitch) R_x(roll).
        """
        rot, pos = self.R[0], self.P[0]
        pitch = float(np.arcsin(np.clip(-rot[2, 0], -1.0, 1.0)))
        yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
        roll = float(np.arctan2(rot[2, 1], rot[2, 2]))
        return np.array([*pos, yaw, pitch, roll])

    def point(self, joint: int, offset: np.ndarray) -> np.ndarray:
        """The world position [m] of the point at ``offset`` [m] in ``joint``'s frame."""
        return self.P[joint] + self.R[joint] @ offset

    def points(self, joints: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """World positions (m, 3) [m] of points at ``offsets`` (m, 3) in ``joints`` (m,)."""
        return self.P[joints] + np.einsum("mij,mj->mi", self.R[joints], offsets)

    def rotation(self, joint: int) -> np.ndarray:
        return self.R[joint]

    def point_jacobian(self, joint: int, x: np.ndarray) -> np.ndarray:
        """∂x/∂q_active of world point ``x`` fixed in ``joint``'s frame (3 × n)."""
        if not self.want_jacobians:
            return self._zeros
        skew, shift = self._columns()
        return (skew @ x + shift).T @ self._shape.signed_coupling(joint)

    def point_jacobians(self, joints: np.ndarray, x: np.ndarray) -> np.ndarray:
        """∂x_i/∂q_active of world points ``x`` (m, 3) fixed in ``joints`` (m,): (m, 3, n)."""
        if not self.want_jacobians:
            return np.zeros((len(joints), 3, len(self.active)))
        skew, shift = self._columns()
        cols = (np.einsum("kij,mj->mik", skew, x) + shift.T) * self._shape.signs[joints][:, None]
        return cols @ self._shape.coupling

    def gradient_rows(self, joints: np.ndarray, x: np.ndarray, grad: np.ndarray) -> np.ndarray:
        """∇f_i · ∂x_i/∂q_active for world points ``x`` (m, 3) fixed in ``joints`` (m,) and
        gradients ``grad`` (m, 3) with respect to them: (m × n).
        """
        if not self.want_jacobians:
            return np.zeros((len(joints), len(self.active)))
        skew, shift = self._columns()
        per_dof = np.einsum("mi,kij,mj->mk", grad, skew, x) + grad @ shift.T
        return (per_dof * self._shape.signs[joints]) @ self._shape.coupling

    def direction_jacobian(self, joint: int, v: np.ndarray) -> np.ndarray:
        """∂v/∂q_active of a world direction ``v`` fixed in ``joint``'s frame (3 × n)."""
        if not self.want_jacobians:
            return self._zeros
        skew, _ = self._columns()
        return (skew @ v).T @ self._shape.signed_coupling(joint)

    def com(self) -> tuple[np.ndarray, np.ndarray]:
        """The whole-body centre of mass [m] and its Jacobian (3 × n), all segments at once:
        ∂c/∂θ_k = S_k (Σ_s w_sk x_s) + W_k e_k (:meth:`_columns`) with w_sk = ±m_s/M for the
        segments that degree of freedom k moves and W_k = Σ_s w_sk.
        """
        shape = self._shape
        points = self.points(shape.com_joints, shape.com_offsets)
        c = shape.com_masses @ points / self.body.total_mass
        if not self.want_jacobians:
            return c, self._zeros
        skew, shift = self._columns()
        pulled = shape.com_weights.T @ points  # dofs × 3
        cols = np.einsum("kij,kj->ki", skew, pulled) + shape.com_total[:, None] * shift
        return c, cols.T @ shape.coupling


#: [a]ₓ = a @ _SKEW, reshaped to 3 × 3 (row-major: [[0, −z, y], [z, 0, −x], [−y, x, 0]]).
_SKEW = np.zeros((3, 9))
_SKEW[[2, 1, 2, 0, 1, 0], [1, 2, 3, 5, 6, 7]] = [-1.0, 1.0, 1.0, -1.0, -1.0, 1.0]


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
