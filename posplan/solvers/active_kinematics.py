"""Forward kinematics restricted to what one placement problem moves (paper §3.2).

A positioner evaluates the same few control points hundreds of times while only the active
parameters change. :class:`ActiveKinematics` runs :func:`~posplan.body.kinematics.walk` once
over every joint the problem needs, keeps the frames of the joints that no active parameter
moves, and from then on walks only the moving joints, so that a 7-DOF arm costs seven rotations
rather than the whole figure's ninety.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from posplan.body import Body
from posplan.body.kinematics import NUMPY, ancestor_dofs, walk


class ActiveKinematics:
    """Positions and Jacobians (with respect to the ``active`` parameters) of points fixed in
    the frames of ``joints``, for postures that differ from ``base`` only in those parameters.
    """

    def __init__(self, body: Body, active: Sequence[int], base: np.ndarray,
                 joints: Iterable[int]) -> None:
        self.body = body
        self.active = np.array(active, dtype=int)
        self.base = np.array(base, dtype=float)
        needed: set[int] = set()
        for j in joints:
            needed |= body.ancestors[j]
        is_active = np.isin(body.dof_param, self.active)
        moving_joints = set(body.dof_joint[is_active].tolist())
        moved_by = {j for j in needed if body.ancestors[j] & moving_joints}
        self.static = _static_frames(body, self.base, frozenset(needed - moved_by))
        self.moving = sorted(moved_by)
        self.active_dofs = np.flatnonzero(is_active)
        self._coupling = body.coupling[self.active_dofs][:, self.active]
        self._per_joint: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.frames: dict[int, tuple[np.ndarray, np.ndarray]] = dict(self.static)
        self.axes: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def update(self, x: np.ndarray) -> None:
        """Recompute the moving joints' frames for active parameter values ``x``."""
        theta = self.body.coupling[:, self.active] @ (x - self.base[self.active]) + (
            self.body.coupling @ self.base)
        self.frames, self.axes = walk(self.body, theta, NUMPY, self.moving, self.static)

    def point(self, joint: int, offset: np.ndarray) -> np.ndarray:
        rot, pos = self.frames[joint]
        return pos + rot @ offset

    def rotation(self, joint: int) -> np.ndarray:
        return self.frames[joint][0]

    def _dofs_of(self, joint: int) -> tuple[np.ndarray, np.ndarray]:
        cached = self._per_joint.get(joint)
        if cached is None:
            mine = set(ancestor_dofs(self.body)[joint].tolist())
            rows = np.array([k for k, d in enumerate(self.active_dofs) if d in mine], dtype=int)
            cached = (self.active_dofs[rows], self._coupling[rows])
            self._per_joint[joint] = cached
        return cached

    def point_jacobian(self, joint: int, x: np.ndarray) -> np.ndarray:
        """∂x/∂q_active of world point ``x`` fixed in ``joint``'s frame (3 × n)."""
        dofs, coupling = self._dofs_of(joint)
        if len(dofs) == 0:
            return np.zeros((3, len(self.active)))
        axes = np.array([self.axes[d][0] for d in dofs])
        anchors = np.array([self.axes[d][1] for d in dofs])
        rotation = self.body.dof_is_rotation[dofs, None]
        cols = np.where(rotation, np.cross(axes, x - anchors), axes)
        return cols.T @ coupling

    def direction_jacobian(self, joint: int, v: np.ndarray) -> np.ndarray:
        """∂v/∂q_active of a world direction ``v`` fixed in ``joint``'s frame (3 × n)."""
        dofs, coupling = self._dofs_of(joint)
        if len(dofs) == 0:
            return np.zeros((3, len(self.active)))
        axes = np.array([self.axes[d][0] for d in dofs])
        cols = np.cross(axes, v) * self.body.dof_is_rotation[dofs, None]
        return cols.T @ coupling


def _static_frames(body: Body, base: np.ndarray, joints: frozenset[int]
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
