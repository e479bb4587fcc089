"""The placement problem every positioner solves (paper §3.2; DESIGN.md §7).

"The body positioner ... tries to find a body posture that achieves a given set of motions and
constraints." A :class:`PlacementProblem` holds the body, the task-space goals (a control point
at a position, a control vector aligned with a direction, each with its pivot, weight and
tolerance), the constraints (feet fixed on the ground, balance, joint limits, clearance from
scene geometry, regions for a control point), the active posture parameters (the chains
between the goals' pivots and control parts) and a seed posture. :func:`placement_problem`
builds and validates it; every backend solves the same object.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from math import isfinite, radians

import numpy as np

from posplan.body import Body, BodyError, Pose
from posplan.body.balance import halfplanes, support_polygon
from posplan.body.control import default_pivot
from posplan.errors import PosplanError


class ProblemError(PosplanError):
    """A placement problem that cannot be built: an unknown name, a bad number."""


@dataclass(frozen=True)
class PointGoal:
    """Bring control point ``point`` to ``target`` [m], moving the chain from ``pivot``
    (by default the point's pivot of the paper's Table 1, :data:`~posplan.body.control.
    DEFAULT_PIVOTS`).

    Potential: P = ½ w ‖x(q) − target‖² [m²]. Met when ‖x − target‖ ≤ ``tolerance`` [m].
    """

    point: str
    target: tuple[float, float, float]
    pivot: str = ""
    weight: float = 1.0
    tolerance: float = 1e-3
    name: str = ""

    @property
    def label(self) -> str:
        return self.name or self.point

    @property
    def pivot_name(self) -> str:
        return self.pivot or default_pivot(self.point)


@dataclass(frozen=True)
class VectorGoal:
    """Align control vector ``vector`` with ``direction`` (normalised), moving the chain from
    ``pivot`` (by default the vector's pivot of the paper's Table 2).

    Potential: P = ½ w ‖ℓ (v(q) − d)‖² with ℓ = :data:`VECTOR_SCALE` [m] turning directions
    into lengths comparable with point goals. Met when the angle between v and d is at most
    ``tolerance`` [rad].
    """

    vector: str
    direction: tuple[float, float, float]
    pivot: str = ""
    weight: float = 1.0
    tolerance: float = radians(1.0)
    name: str = ""

    @property
    def label(self) -> str:
        return self.name or self.vector

    @property
    def pivot_name(self) -> str:
        return self.pivot or default_pivot(self.vector)


#: Length [m] that turns a unit-vector error into a position-like residual: about a forearm.
VECTOR_SCALE = 0.3

Goal = PointGoal | VectorGoal


@dataclass(frozen=True)
class FeetFixed:
    """Both feet stay where the seed posture puts them (flat, in place). Met when no sole
    point moved more than ``tolerance`` [m].
    """

    tolerance: float = 1e-3
    name: str = "feet fixed"


@dataclass(frozen=True)
class Balance:
    """The ground projection of the centre of mass stays inside the support polygon of the
    fixed feet with at least ``margin`` [m] to spare (paper §3.3).
    """

    margin: float = 0.0
    name: str = "balance"


@dataclass(frozen=True)
class JointLimits:
    """Every active parameter within its maximal range, or its comfortable one."""

    comfortable: bool = False
    name: str = "joint limits"


@dataclass(frozen=True)
class HalfSpace:
    """The points x with n · x ≤ offset (``normal`` need not be unit; it is normalised)."""

    normal: tuple[float, float, float]
    offset: float


@dataclass(frozen=True)
class Box:
    """An axis-aligned box, ``lower`` ≤ x ≤ ``upper`` [m]."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]


@dataclass(frozen=True)
class Region:
    """Control point ``point`` must stay inside ``shape`` (``keep="inside"``) or out of it
    (``keep="outside"``), e.g. "under the table top" or "away from the legs" (paper §3.2).
    Met when the point is at most ``tolerance`` [m] on the wrong side.
    """

    name: str
    point: str
    shape: HalfSpace | Box
    keep: str = "inside"
    tolerance: float = 1e-4


#: A signed-distance callback: world points (n, 3) → distances (n,) [m] and gradients (n, 3).
DistanceField = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Clearance:
    """Control points ``points`` keep at least ``radius`` + ``margin`` [m] from the scene
    geometry whose signed distance ``distance`` gives (positive outside the geometry).
    """

    name: str
    distance: DistanceField
    points: tuple[str, ...]
    radius: tuple[float, ...] = ()
    margin: float = 0.0
    tolerance: float = 1e-4


Constraint = FeetFixed | Balance | JointLimits | Region | Clearance


@dataclass(frozen=True)
class PlacementProblem:
    """A validated problem (build it with :func:`placement_problem`).

    ``active`` are indices into ``body.params``; ``lower``/``upper`` their bounds (maximal or
    comfortable limits); ``seed`` a full posture. ``feet`` maps each side to its three fixed
    sole points (heel, ball, ball's outer edge) as ``(joint, offset (3, 3), target (3, 3))``
    when the feet are fixed; ``support`` is the balance half-plane set ``(A, b)`` of the fixed
    feet's support polygon.
    """

    body: Body
    goals: tuple[Goal, ...]
    constraints: tuple[Constraint, ...]
    active: tuple[int, ...]
    seed: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    feet: dict[str, tuple[int, np.ndarray, np.ndarray]] = field(default_factory=dict)
    support: tuple[np.ndarray, np.ndarray] | None = None
    polygon: np.ndarray | None = None

    def constraint(self, kind: type) -> list:
        return [c for c in self.constraints if isinstance(c, kind)]

    @property
    def balance(self) -> Balance | None:
        found = self.constraint(Balance)
        return found[0] if found else None

    def moves(self, joint: int) -> bool:
        """Whether some active parameter moves ``joint``'s frame."""
        body = self.body
        owners = {
            int(body.dof_joint[d])
            for d in range(len(body.dofs))
            if body.dof_param[d] in self.active
        }
        return bool(owners & body.ancestors[joint])

    def posture(self, x: np.ndarray) -> np.ndarray:
        """The full posture for values ``x`` of the active parameters."""
        q = self.seed.copy()
        q[list(self.active)] = x
        return q


def placement_problem(
    body: Body,
    goals: Sequence[Goal],
    constraints: Sequence[Constraint] = (FeetFixed(), Balance(), JointLimits()),
    active: Sequence[int | str] | None = None,
    seed: np.ndarray | None = None,
) -> PlacementProblem:
    """Build and check a :class:`PlacementProblem`.

    ``active`` defaults to the union of each goal's chain from its pivot
    (:meth:`~posplan.body.model.Body.chain`); it may also list parameter or joint names.
    ``seed`` defaults to the neutral posture and is clipped into the limits. Raises
    :class:`ProblemError` naming the goal or constraint and the bad field.
    """
    if not goals:
        raise ProblemError("a placement problem needs at least one goal")
    seed = body.neutral() if seed is None else np.array(seed, dtype=float)
    if seed.shape != (len(body.params),) or not np.all(np.isfinite(seed)):
        raise ProblemError(f"seed: expected {len(body.params)} finite posture parameters")
    for i, goal in enumerate(goals, 1):
        _check_goal(body, i, goal)
    for c in constraints:
        _check_constraint(body, c)
    chosen = _active(body, goals, active)
    comfortable = any(isinstance(c, JointLimits) and c.comfortable for c in constraints)
    lo_all, hi_all = (
        (body.comfort_lower, body.comfort_upper) if comfortable else (body.lower, body.upper)
    )
    lower, upper = lo_all[chosen].copy(), hi_all[chosen].copy()
    seed = seed.copy()
    seed[chosen] = np.clip(seed[chosen], lower, upper)
    wants_feet = any(isinstance(c, FeetFixed) for c in constraints)
    wants_balance = any(isinstance(c, Balance) for c in constraints)
    pose = Pose(body, seed, hands=False) if wants_feet or wants_balance else None
    feet = _fixed_feet(body, pose) if pose is not None and wants_feet else {}
    support = polygon = None
    if pose is not None and wants_balance:
        polygon = support_polygon(pose)
        if len(polygon) < 3:
            raise ProblemError(
                "balance: no foot of the seed posture stands on the ground "
                "(z = 0), so there is no support polygon"
            )
        support = halfplanes(polygon)
    for array in (seed, lower, upper):
        array.setflags(write=False)
    return PlacementProblem(
        body,
        tuple(goals),
        tuple(constraints),
        tuple(chosen),
        seed,
        lower,
        upper,
        feet,
        support,
        polygon,
    )


def _check_goal(body: Body, i: int, goal: Goal) -> None:
    where = f"goal {i} ({goal.label})"
    try:
        if isinstance(goal, PointGoal):
            if goal.point != "com":  # the centre of mass is a control point of its own
                body.point(goal.point)
            values = goal.target
        elif isinstance(goal, VectorGoal):
            body.vector(goal.vector)
            values = goal.direction
        else:
            raise ProblemError(f"{where}: expected a PointGoal or a VectorGoal")
        part = _part_joints(body, goal)[0]
        body.pivot_joint(goal.pivot_name, part)
    except BodyError as exc:
        raise ProblemError(f"{where}: {exc}") from None
    field_name = "target" if isinstance(goal, PointGoal) else "direction"
    if len(values) != 3 or not all(isinstance(v, int | float) and isfinite(v) for v in values):
        raise ProblemError(
            f"{where}: {field_name} must be three finite numbers, got {tuple(values)!r}"
        )
    if isinstance(goal, VectorGoal) and np.linalg.norm(values) < 1e-12:
        raise ProblemError(f"{where}: direction must not be the zero vector")
    if not (isfinite(goal.weight) and goal.weight > 0):
        raise ProblemError(f"{where}: weight must be a positive number, got {goal.weight!r}")
    if not (isfinite(goal.tolerance) and goal.tolerance > 0):
        raise ProblemError(f"{where}: tolerance must be positive, got {goal.tolerance!r}")


def _check_constraint(body: Body, c: Constraint) -> None:
    if isinstance(c, Region | Clearance):
        for name in (c.point,) if isinstance(c, Region) else c.points:
            try:
                body.point(name)
            except BodyError as exc:
                raise ProblemError(f"constraint {c.name!r}: {exc}") from None
    if isinstance(c, Region):
        if c.keep not in ("inside", "outside"):
            raise ProblemError(f"constraint {c.name!r}: keep must be 'inside' or 'outside'")
        numbers = (
            (*c.shape.normal, c.shape.offset)
            if isinstance(c.shape, HalfSpace)
            else (*c.shape.lower, *c.shape.upper)
        )
        if not all(isfinite(v) for v in numbers):
            raise ProblemError(f"constraint {c.name!r}: the region has a non-finite number")
        if isinstance(c.shape, HalfSpace) and np.linalg.norm(c.shape.normal) < 1e-12:
            raise ProblemError(f"constraint {c.name!r}: the half-space normal must not be zero")
        if isinstance(c.shape, Box) and any(a > b for a, b in zip(c.shape.lower, c.shape.upper)):
            raise ProblemError(f"constraint {c.name!r}: the box's lower corner exceeds its upper")
    if isinstance(c, Clearance) and c.radius and len(c.radius) != len(c.points):
        raise ProblemError(f"constraint {c.name!r}: give one radius per point")
    if isinstance(c, Balance) and not isfinite(c.margin):
        raise ProblemError("balance: margin must be a finite number of metres")


def _part_joints(body: Body, goal: Goal) -> list[int]:
    if isinstance(goal, PointGoal):
        if goal.point == "com":
            return sorted({s.joint for s in body.segments})
        return [body.point(goal.point).joint]
    cv = body.vector(goal.vector)
    if cv.between is None:
        return [cv.joint]
    return [body.point(n).joint for n in cv.between]


def _active(body: Body, goals: Sequence[Goal], active: Sequence[int | str] | None) -> list[int]:
    if active is None:
        chosen: set[int] = set()
        for goal in goals:
            for part in _part_joints(body, goal):
                chosen.update(body.chain(part, body.pivot_joint(goal.pivot_name, part)))
        return sorted(chosen)
    out: set[int] = set()
    for item in active:
        if isinstance(item, int) and 0 <= item < len(body.params):
            out.add(item)
        elif isinstance(item, str) and item in body.param_index:
            out.add(body.param_index[item])
        elif isinstance(item, str) and item in body.joint_index:
            out.update(body._params_of({body.joint_index[item]}))
        else:
            raise ProblemError(f"active: {item!r} is neither a posture parameter nor a joint")
    return sorted(out)


def _fixed_feet(body: Body, pose: Pose) -> dict[str, tuple[int, np.ndarray, np.ndarray]]:
    half = body.measures.height("foot_breadth") / 2.0
    feet = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        heel, ball = body.point(f"{side}_heel"), body.point(f"{side}_ball")
        offsets = np.array([heel.offset, ball.offset, np.add(ball.offset, (0.0, sign * half, 0.0))])
        targets = np.array([pose.local_point(heel.joint, o) for o in offsets])
        feet[side] = (heel.joint, offsets, targets)
    return feet
