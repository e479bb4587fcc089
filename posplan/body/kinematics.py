"""Forward kinematics of the figure, written once for numpy and for CasADi.

:func:`walk` is the kinematic definition: it visits the joints in topological order and, for
each, places its origin at the parent's origin plus the parent's rotation of its offset, then
applies its degrees of freedom in order (a translation along, or a rotation about, its axis in
the current frame). It is generic over the arithmetic it uses (:class:`NumpyOps` here,
:class:`~posplan.body.symbolic.CasadiOps` for the symbolic model), so that the numeric and the
symbolic kinematics cannot drift apart.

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

    def __init__(self) -> None:
        self._axes: dict[bytes, tuple[int, float, tuple[np.ndarray, ...]]] = {}

    def rotation(self, axis: np.ndarray, angle: float) -> np.ndarray:
        key = axis.tobytes()
        known = self._axes.get(key)
        if known is None:
            column, sign = _principal(axis)
            outer = np.outer(axis, axis)
            x, y, z = axis
            skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            known = self._axes[key] = (column, sign, (outer, np.eye(3) - outer, skew))
        column, sign, (outer, rest, skew) = known
        c, s = cos(angle), sin(angle) * sign
        # About ±x, ±y or ±z the matrix is written out; any other axis takes Rodrigues'
        # formula regrouped, R = a aᵀ + cos θ (I − a aᵀ) + sin θ [a]ₓ.
        if column == 0:
            return np.array(((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c)))
        if column == 1:
            return np.array(((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c)))
        if column == 2:
            return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))
        return outer + c * rest + sin(angle) * skew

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

    def joint_turns(
        self, body: Body, joints: tuple[int, ...], theta: np.ndarray
    ) -> dict[int, tuple[np.ndarray, np.ndarray, list[int]]]:
        """For each joint whose degrees of freedom are all rotations: the product of its
        rotations, R = R₁ R₂ R₃, and each degree of freedom's axis in the joint's frame
        before it turns (a₁, R₁ a₂, R₁ R₂ a₃, as columns), computed for all joints at once.
        """
        if len(joints) < BATCH_FROM:
            return {}  # for a short chain the batch costs more than it saves
        layout = _turn_layout(body, joints)
        if layout is None:
            return {}
        owners, dof_ids, slots, outer, rest, skew, local_axes = layout
        angles = np.append(np.asarray(theta, dtype=float), 0.0)[slots]  # padding reads 0
        c, s = np.cos(angles)[..., None, None], np.sin(angles)[..., None, None]
        turns = outer + c * rest + s * skew  # joints × 3 × 3 × 3
        first, second, third = turns[:, 0], turns[:, 1], turns[:, 2]
        two = first @ second
        product = two @ third
        axes = np.stack(
            [
                local_axes[:, 0],
                np.einsum("jik,jk->ji", first, local_axes[:, 1]),
                np.einsum("jik,jk->ji", two, local_axes[:, 2]),
            ],
            axis=2,
        )
        return {
            j: (product[i], axes[i][:, : len(ids)], ids)
            for i, (j, ids) in enumerate(zip(owners, dof_ids))
        }


#: The number of joints from which :meth:`NumpyOps.joint_turns` batches their rotations.
BATCH_FROM = 8


def _turn_layout(body: Body, joints: tuple[int, ...]) -> tuple | None:
    """The constant arrays :meth:`NumpyOps.joint_turns` needs for ``joints``, kept per body:
    each joint's rotation degrees of freedom padded to three with a zero-angle slot, and
    Rodrigues' three matrices for each slot's axis.
    """
    cache = body.__dict__.setdefault("_turn_layouts", {})
    if joints in cache:
        return cache[joints]
    plan = _plan(body)
    owners, dof_ids, slot_rows = [], [], []
    for j in joints:
        dofs = plan[j][2]
        if not dofs or not all(rotates for _, _, rotates, _, _ in dofs) or len(dofs) > 3:
            continue
        owners.append(j)
        dof_ids.append([d for d, *_ in dofs])
        slot_rows.append([d for d, *_ in dofs] + [-1] * (3 - len(dofs)))
    if not owners:
        cache[joints] = None
        return None
    slots = np.array(slot_rows)
    axes = np.where((slots >= 0)[..., None], body.dof_axis[np.maximum(slots, 0)], 0.0)
    outer = np.einsum("jsi,jsk->jsik", axes, axes)
    eye = np.broadcast_to(np.eye(3), outer.shape)
    rest = np.where((slots >= 0)[..., None, None], eye - outer, 0.0)
    outer = np.where((slots >= 0)[..., None, None], outer, eye)  # a padded slot turns by I
    x, y, z = axes[..., 0], axes[..., 1], axes[..., 2]
    zero = np.zeros_like(x)
    skew = np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2
    )
    theta_slots = np.where(slots >= 0, slots, len(body.dofs))  # the padding reads a zero
    layout = (owners, dof_ids, theta_slots, outer, rest, skew, axes)
    if len(cache) >= 64:
        cache.pop(next(iter(cache)))
    cache[joints] = layout
    return layout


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
    frames: dict[int, tuple[Any, Any]] = dict(known or {})
    axes: dict[int, tuple[Any, Any]] = {}
    plan = _plan(body)
    joints = tuple(joints)
    # Numeric arithmetic may turn every joint's own rotations at once (the same products,
    # batched); each joint then costs two products with its parent's frame.
    batched = ops.joint_turns(body, joints, theta) if hasattr(ops, "joint_turns") else {}
    for j in joints:
        parent, offset, dofs = plan[j]
        if parent < 0:
            rot, pos = ops.identity(), ops.zero()
        else:
            prot, ppos = frames[parent]
            rot, pos = prot, ops.add(ppos, ops.apply(prot, offset))
        turn = batched.get(j)
        if turn is not None:
            local, local_axes, ids = turn
            world_axes = ops.compose(rot, local_axes)
            for i, d in enumerate(ids):
                axes[d] = (world_axes[:, i], pos)
            frames[j] = (ops.compose(rot, local), pos)
            continue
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
            (
                int(body.parent[j]),
                body.offsets[j],
                [
                    (
                        d,
                        body.dof_axis[d],
                        bool(body.dof_is_rotation[d]),
                        *_principal(body.dof_axis[d]),
                    )
                    for d in by_joint[j]
                ],
            )
            for j in range(len(body.joints))
        ]
        body.__dict__["_walk_plan"] = cached
    return cached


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
        frames, axes = walk(body, theta, NUMPY, range(count))
        self.rotations = np.array([frames[j][0] for j in range(count)])
        self.positions = np.array([frames[j][1] for j in range(count)])
        n_dofs = len(body.dofs)
        self.axes = np.zeros((n_dofs, 3))
        self.anchors = np.zeros((n_dofs, 3))
        for d, (axis, anchor) in axes.items():
            self.axes[d], self.anchors[d] = axis, anchor

    # -- positions ------------------------------------------------------------------------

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

    # -- Jacobians ------------------------------------------------------------------------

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
            d = self.point(b) - self.point(a)
            length = np.linalg.norm(d)
            u = d / length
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
