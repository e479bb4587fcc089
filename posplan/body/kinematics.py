"""Forward kinematics of the figure, written once for numpy and for CasADi.

:func:`walk` is the kinematic definition: it visits the joints in topological order and, for
each, places its origin at the parent's origin plus the parent's rotation of its offset, then
applies its degrees of freedom in order (a translation along, or a rotation about, its axis in
the current frame). It is generic over the arithmetic it uses (:class:`NumpyOps` here,
:class:`~posplan.body.symbolic.CasadiOps` for the symbolic model), so that the numeric and the
symbolic kinematics cannot drift apart; numpy walks many joints at once (:class:`WalkLayout`).

:class:`Pose` evaluates it numerically for a posture and gives world positions of control
points and vectors, their analytic Jacobians with respect to the posture parameters (for a
rotation about world axis a through point c, ∂x/∂θ = a × (x − c); for a translation along a,
∂x/∂θ = a; then ∂/∂q = ∂/∂θ · B), and the whole-body centre of mass with its Jacobian.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from math import cos, sin
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from posplan.body.model import Body


class Ops(Protocol):
    """The arithmetic :func:`walk` needs: 3×3 rotations, 3-vectors and their products."""

    def identity(self) -> Any: ...
    def zero(self) -> Any: ...
    def rotation(self, axis: np.ndarray, angle: Any) -> Any: ...
    def principal_rotation(self, column: int, sign: float, angle: Any) -> Any: ...
    def compose(self, a: Any, b: Any) -> Any: ...
    def apply(self, r: Any, v: Any) -> Any: ...
    def add(self, a: Any, b: Any) -> Any: ...
    def scale(self, v: Any, s: Any) -> Any: ...


class NumpyOps:
    """Numeric arithmetic for :func:`walk` (floats and numpy arrays)."""

    def identity(self) -> np.ndarray:
        return np.eye(3)

    def zero(self) -> np.ndarray:
        return np.zeros(3)

    def rotation(self, axis: np.ndarray, angle: float) -> np.ndarray:
        column, sign = _principal(axis)
        if column >= 0:
            return self.principal_rotation(column, sign, angle)
        # About any other axis, Rodrigues' formula regrouped: a aᵀ + cos θ (I − a aᵀ) + sin θ [a]ₓ.
        outer, skew = np.outer(axis, axis), np.cross(axis, np.eye(3)).T
        return outer + cos(angle) * (np.eye(3) - outer) + sin(angle) * skew

    def principal_rotation(self, column: int, sign: float, angle: float) -> np.ndarray:
        """A rotation about ``sign`` times the x, y or z axis (``column`` 0, 1 or 2)."""
        c, s = cos(angle), sin(angle) * sign
        if column == 0:
            return np.array(((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c)))
        if column == 1:
            return np.array(((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c)))
        return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))

    def compose(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return a @ b

    def apply(self, r: np.ndarray, v: np.ndarray) -> np.ndarray:
        return r @ v

    def add(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return a + b

    def scale(self, v: np.ndarray, s: float) -> np.ndarray:
        return v * s


#: The number of joints from which :func:`walk` does numpy's arithmetic on arrays
#: (:class:`WalkLayout`) rather than joint by joint.
BATCH_FROM = 8


class WalkLayout:
    """:func:`walk` for the joints ``joints`` (topological order; each one's parent walked
    before it, in ``known`` or none) as index arrays, for numpy to walk them all at once.

    A joint's own degrees of freedom (translations before rotations) give its transform in
    its parent's frame: R = R₁ R₂ R₃ by Rodrigues' formula (padded with slots that turn by
    I), and the offset plus the translations. The world frames follow by pointer jumping on
    4 × 4 transforms: each, relative to an ancestor, is composed with that ancestor's,
    T ← T_anc T, and the ancestor becomes the ancestor's, ⌈log₂ depth⌉ rounds in all.
    ``dofs`` (default: all the joints') are those whose world axes :meth:`frames` returns.
    """

    def __init__(
        self,
        body: Body,
        joints: tuple[int, ...],
        known: tuple[int, ...] = (),
        dofs: tuple[int, ...] | None = None,
    ) -> None:
        plan = _plan(body)
        self.joints, self.known = joints, known
        n, world = len(joints), len(joints) + len(known)
        row = {j: i for i, j in enumerate((*joints, *known))}
        parent = np.array([row.get(plan[j][0], world) for j in joints], dtype=int)
        for j, p in zip(joints, parent):  # a parent is walked before, known, or none
            if plan[j][0] >= 0 and (p >= row[j] if p < n else plan[j][0] not in known):
                raise ValueError(f"walk: joint {j}'s parent is neither walked before it nor known")
        self.parent = parent
        pad = len(body.dofs)  # the padding reads a zero angle
        turns, shifts, at = [[pad] * 3 for _ in joints], [[pad] * 3 for _ in joints], {}
        for i, j in enumerate(joints):
            kinds = [rotates for _, _, rotates, _, _ in plan[j][2]]
            if kinds != sorted(kinds) or kinds.count(True) > 3 or kinds.count(False) > 3:
                raise ValueError(f"walk: joint {j} must translate (≤ 3) before it rotates (≤ 3)")
            for s, d in enumerate(d for d, _, rotates, _, _ in plan[j][2] if not rotates):
                shifts[i][s], at[d] = d, (i, s, False)
            for s, d in enumerate(d for d, _, rotates, _, _ in plan[j][2] if rotates):
                turns[i][s], at[d] = d, (i, s, True)
        axis = np.vstack([body.dof_axis, np.zeros(3)])
        self.turns, self.shifts = np.array(turns), np.array(shifts)
        self.turn_axes, self.shift_axes = axis[self.turns], axis[self.shifts]
        self.translates = bool(np.any(self.shifts < pad))
        on = (self.turns < pad)[..., None, None]
        outer = np.einsum("jsi,jsk->jsik", self.turn_axes, self.turn_axes)
        eye = np.broadcast_to(np.eye(3), outer.shape)
        self.outer = np.where(on, outer, eye)  # a padded slot turns by I
        self.rest = np.where(on, eye - outer, 0.0)
        # [a]ₓ, column k being a × e_k.
        self.skew = np.swapaxes(np.cross(self.turn_axes[..., None, :], np.eye(3)), -1, -2)
        self.offsets = np.array([plan[j][1] if plan[j][0] >= 0 else np.zeros(3) for j in joints])
        self.dofs = np.array(sorted(at) if dofs is None else dofs, dtype=int)
        where = np.array([at[d] for d in self.dofs.tolist()], dtype=int).reshape(-1, 3)
        self.dof_rows, self.dof_slots, self.dof_turns = where[:, 0], where[:, 1], where[:, 2] == 1
        # The pointer-jumping rounds: the rows still short of the known frames, and their
        # ancestors in that round.
        anc = np.append(parent, np.full(len(known) + 1, world))
        self.rounds: list[tuple[np.ndarray, np.ndarray]] = []
        while np.any(anc[:n] != world):
            sel = np.flatnonzero(anc[:n] != world)
            self.rounds.append((sel, anc[sel].copy()))
            anc[sel] = anc[anc[sel]]

    def frames(
        self, theta: np.ndarray, known_rot: np.ndarray | None = None, known_pos=None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """World rotations (n, 3, 3) and origins (n, 3) [m] of the joints, the world axes and
        anchors (its joint's origin) [m] of :attr:`dofs` (dofs, 3), from the ``known``
        joints' world rotations (k, 3, 3) and origins (k, 3).
        """
        angles = np.append(np.asarray(theta, dtype=float), 0.0)
        turning = angles[self.turns]
        c, s = np.cos(turning)[..., None, None], np.sin(turning)[..., None, None]
        turns = self.outer + c * self.rest + s * self.skew  # joints × 3 slots × 3 × 3
        # Each joint's rotations' axes in its parent's frame, a₁, R₁ a₂, R₁ R₂ a₃, and the
        # product R₁ R₂ R₃.
        axes = np.empty((len(self.joints), 3, 3))
        axes[:, :, 0] = self.turn_axes[:, 0]
        product = turns[:, 0]
        for k in (1, 2):
            axes[:, :, k] = np.einsum("jik,jk->ji", product, self.turn_axes[:, k])
            product = product @ turns[:, k]
        origin = self.offsets
        if self.translates:  # the pelvis's x, y and z, along its parent's (the world's) axes
            origin = origin + np.einsum("jsi,js->ji", self.shift_axes, angles[self.shifts])
        n, k = len(self.joints), len(self.known)
        t = np.zeros((n + k + 1, 4, 4))
        t[:, 3, 3] = 1.0
        t[:n, :3, :3], t[:n, :3, 3], t[n + k, :3, :3] = product, origin, np.eye(3)
        if k:
            t[n : n + k, :3, :3], t[n : n + k, :3, 3] = known_rot, known_pos
        for sel, anc in self.rounds:
            t[sel] = t[anc] @ t[sel]
        rot, pos = t[:n, :3, :3], t[:n, :3, 3]
        # A rotation's axis turns with its parent's frame; a translation's is its parent's.
        rows, slots = self.dof_rows, self.dof_slots
        local = np.where(
            self.dof_turns[:, None], axes[rows, :, slots], self.shift_axes[rows, slots]
        )
        world_axes = np.einsum("dik,dk->di", t[self.parent[rows], :3, :3], local)
        return rot, pos, world_axes, pos[rows]


def walk_layout(
    body: Body,
    joints: tuple[int, ...],
    known: tuple[int, ...] = (),
    dofs: tuple[int, ...] | None = None,
) -> WalkLayout:
    """The :class:`WalkLayout` of ``joints`` from ``known``, kept per body (the last 64)."""
    cache = body.__dict__.setdefault("_walk_layouts", {})
    key = (joints, known, dofs)
    found = cache.get(key)
    if found is None:
        if len(cache) >= 64:
            cache.pop(next(iter(cache)))
        found = cache[key] = WalkLayout(body, joints, known, dofs)
    return found


NUMPY = NumpyOps()


def walk(
    body: Body,
    theta: Sequence[Any],
    ops: Ops,
    joints: Iterable[int],
    known: dict[int, tuple[Any, Any]] | None = None,
) -> tuple[dict[int, tuple[Any, Any]], dict[int, tuple[Any, Any]]]:
    """Joint frames and degree-of-freedom axes for joint values ``theta`` (one per entry of
    ``body.dofs``).

    ``joints`` are visited in order; each one's parent must be visited before it or be in
    ``known`` (frames computed earlier). Returns ``frames`` (joint → world rotation of its
    frame after its own degrees of freedom, world position of its origin) and ``axes``
    (dof → world axis, world point on the axis) with the axis taken in the frame the degree
    of freedom acts in.
    """
    joints = tuple(joints)
    if isinstance(ops, NumpyOps) and len(joints) >= BATCH_FROM:
        return _walk_arrays(body, np.asarray(theta, dtype=float), joints, known or {})
    frames: dict[int, tuple[Any, Any]] = dict(known or {})
    axes: dict[int, tuple[Any, Any]] = {}
    plan = _plan(body)
    for j in joints:
        parent, offset, dofs = plan[j]
        if parent < 0:
            rot, pos = ops.identity(), ops.zero()
        else:
            prot, ppos = frames[parent]
            rot, pos = prot, ops.add(ppos, ops.apply(prot, offset))
        for d, axis, rotates, column, sign in dofs:
            # A principal axis's world direction is a column of the frame's rotation.
            world_axis = ops.apply(rot, axis) if column < 0 else rot[:, column] * sign
            axes[d] = (world_axis, pos)
            if rotates:
                turn = (
                    ops.rotation(axis, theta[d])
                    if column < 0
                    else ops.principal_rotation(column, sign, theta[d])
                )
                rot = ops.compose(rot, turn)
            else:
                pos = ops.add(pos, ops.scale(world_axis, theta[d]))
        frames[j] = (rot, pos)
    return frames, axes


def _walk_arrays(
    body: Body, theta: np.ndarray, joints: tuple[int, ...], known: dict[int, tuple[Any, Any]]
) -> tuple[dict[int, tuple[Any, Any]], dict[int, tuple[Any, Any]]]:
    """:func:`walk` for numpy, through the :class:`WalkLayout` of ``joints``."""
    outside = tuple(sorted({int(body.parent[j]) for j in joints} - {*joints, -1}))
    layout = walk_layout(body, joints, outside)
    rots, poss = zip(*(known[j] for j in outside)) if outside else ((), ())
    rot, pos, axes, anchors = layout.frames(theta, np.array(rots), np.array(poss))
    frames = dict(known)
    frames.update(zip(joints, zip(rot, pos)))
    return frames, dict(zip(layout.dofs.tolist(), zip(axes, anchors)))


def _plan(
    body: Body,
) -> list[tuple[int, np.ndarray, list[tuple[int, np.ndarray, bool, int, float]]]]:
    """Per joint: its parent, its offset and its degrees of freedom (index, axis, whether a
    rotation, and for an axis along ±x, ±y or ±z its column and sign, else −1), read once
    from the body's arrays so that :func:`walk` does no indexing.
    """
    cached = body.__dict__.get("_walk_plan")
    if cached is None:
        by_joint = _dofs_by_joint(body)
        cached = [
            (int(body.parent[j]), body.offsets[j], [_dof_entry(body, d) for d in by_joint[j]])
            for j in range(len(body.joints))
        ]
        body.__dict__["_walk_plan"] = cached
    return cached


def _dof_entry(body: Body, d: int) -> tuple[int, np.ndarray, bool, int, float]:
    axis = body.dof_axis[d]
    return (d, axis, bool(body.dof_is_rotation[d]), *_principal(axis))


def _principal(axis: np.ndarray) -> tuple[int, float]:
    nonzero = np.flatnonzero(axis)
    if len(nonzero) == 1 and abs(abs(axis[nonzero[0]]) - 1.0) < 1e-15:
        return int(nonzero[0]), float(axis[nonzero[0]])
    return -1, 1.0


def _dofs_by_joint(body: Body) -> list[list[int]]:
    cached = body.__dict__.get("_dofs_by_joint")
    if cached is None:
        cached = [[] for _ in body.joints]
        for d, j in enumerate(body.dof_joint):
            cached[int(j)].append(d)
        body.__dict__["_dofs_by_joint"] = cached
    return cached


def ancestor_dofs(body: Body) -> list[np.ndarray]:
    """For each joint, the degrees of freedom that move its frame (its own and its
    ancestors'), as an index array.
    """
    cached = body.__dict__.get("_ancestor_dofs")
    if cached is None:
        by_joint = _dofs_by_joint(body)
        cached = [
            np.array(sorted(d for a in body.ancestors[j] for d in by_joint[a]), dtype=int)
            for j in range(len(body.joints))
        ]
        body.__dict__["_ancestor_dofs"] = cached
    return cached


class Pose:
    """The figure in posture ``q`` (numeric forward kinematics of every joint, or of the
    body without the fingers when ``hands`` is false).
    """

    def __init__(self, body: Body, q: np.ndarray, hands: bool = True) -> None:
        self.body = body
        self.q = np.asarray(q, dtype=float)
        theta = body.coupling @ self.q
        count = len(body.joints) if hands else body.body_joints
        layout = walk_layout(body, tuple(range(count)))
        self.rotations, self.positions, axes, anchors = layout.frames(theta)
        self.axes, self.anchors = np.zeros((len(body.dofs), 3)), np.zeros((len(body.dofs), 3))
        self.axes[layout.dofs], self.anchors[layout.dofs] = axes, anchors

    def local_point(self, joint: int, offset: Sequence[float]) -> np.ndarray:
        return self.positions[joint] + self.rotations[joint] @ np.asarray(offset, dtype=float)

    def point(self, name: str) -> np.ndarray:
        """A control point's world position [m]."""
        if name == "com":
            return self.com()
        cp = self.body.point(name)
        return self.local_point(cp.joint, cp.offset)

    def vector(self, name: str) -> np.ndarray:
        """A control vector's world direction (unit)."""
        cv = self.body.vector(name)
        if cv.between is not None:
            d = self.point(cv.between[1]) - self.point(cv.between[0])
            return d / np.linalg.norm(d)
        return self.rotations[cv.joint] @ np.asarray(cv.direction)

    def com(self) -> np.ndarray:
        """The whole-body centre of mass, Σ mᵢ cᵢ / M [m]."""
        total = np.zeros(3)
        for s in self.body.segments:
            total += s.mass * self.local_point(s.joint, s.com)
        return total / self.body.total_mass

    def _dof_jacobian(self, joint: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dofs = ancestor_dofs(self.body)[joint]
        axes = self.axes[dofs]
        moment = np.cross(axes, x - self.anchors[dofs])
        cols = np.where(self.body.dof_is_rotation[dofs, None], moment, axes)
        return dofs, cols

    def point_jacobian(self, name: str, params: Sequence[int] | None = None) -> np.ndarray:
        """∂x/∂q of a control point (3 × number of parameters, or of ``params``) [m/rad]."""
        if name == "com":
            return self.com_jacobian(params)
        cp = self.body.point(name)
        dofs, cols = self._dof_jacobian(cp.joint, self.local_point(cp.joint, cp.offset))
        return cols.T @ self._coupling(dofs, params)

    def vector_jacobian(self, name: str, params: Sequence[int] | None = None) -> np.ndarray:
        """∂v/∂q of a control vector (3 × parameters) [1/rad]."""
        cv = self.body.vector(name)
        if cv.between is not None:
            a, b = cv.between
            u, length = self.vector(name), np.linalg.norm(self.point(b) - self.point(a))
            jd = self.point_jacobian(b, params) - self.point_jacobian(a, params)
            return (np.eye(3) - np.outer(u, u)) @ jd / length
        dofs = ancestor_dofs(self.body)[cv.joint]
        v = self.rotations[cv.joint] @ np.asarray(cv.direction)
        cols = np.cross(self.axes[dofs], v) * self.body.dof_is_rotation[dofs, None]
        return cols.T @ self._coupling(dofs, params)

    def com_jacobian(self, params: Sequence[int] | None = None) -> np.ndarray:
        """∂com/∂q, Σ mᵢ ∂cᵢ/∂q / M (3 × parameters) [m/rad]."""
        n = len(self.body.params) if params is None else len(params)
        total = np.zeros((3, n))
        for s in self.body.segments:
            dofs, cols = self._dof_jacobian(s.joint, self.local_point(s.joint, s.com))
            total += s.mass * (cols.T @ self._coupling(dofs, params))
        return total / self.body.total_mass

    def _coupling(self, dofs: np.ndarray, params: Sequence[int] | None) -> np.ndarray:
        b = self.body.coupling[dofs]
        return b if params is None else b[:, list(params)]
