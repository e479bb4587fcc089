"""The potentials of a placement problem and their gradients (paper §3.2–3.3; Zhao & Badler
1989).

Each task-space condition becomes a potential P_i(q) = ½ ‖r_i(q)‖² of a residual r_i that is
already scaled by √w_i, with Jacobian J_i = ∂r_i/∂q over the active parameters; its *force*
is F_i = −∇P_i = −J_iᵀ r_i (§3.3). Goals are two-sided (r = x − target, r = ℓ (v − d));
constraints become one-sided penalties that vanish where they are met:

- feet fixed: the displacement of three sole points of each foot, weight :data:`HARD` (on
  tiptoe, of the toe segment's three points, and each heel's height kept in its band, one-sided);
- balance: for each support edge e, max(0, m + nₑ · c_xy − bₑ) of the centre of mass c;
- a region: the distance by which the point is on the wrong side of the half-space or box;
- clearance: max(0, radius + margin − d(x)) of the signed distance d;
- the whole body's clearance: max(0, margin − d_k) per capsule k
  (:mod:`posplan.solvers.body_clearance`).

Joint limits are the bounds of the minimisation, not potentials. The comfort objective
(:meth:`Potentials.comfort`) is not among the potentials either: it ranks below all of them and
is lowered only after they are met (:mod:`posplan.solvers.comfort_polish`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posplan.body.comfort import comfort_scales
from posplan.solvers.active_kinematics import ActiveKinematics
from posplan.solvers.body_clearance import capsule_set, clearance_rows
from posplan.solvers.checks import call_distance
from posplan.solvers.goals import VECTOR_SCALE, BodyClearance, Clearance, PointGoal, VectorGoal
from posplan.solvers.problem import PlacementProblem
from posplan.world.regions import Box, HalfSpace, Region

#: Weight of a constraint's penalty relative to a goal of weight 1.
HARD = 1.0e4


@dataclass
class TermValue:
    """One potential at a posture: its ``name``, whether it is a ``goal``, its scaled
    residual ``r`` and Jacobian ``J`` (rows × active parameters). A one-sided constraint also
    keeps its signed rows ``g`` (positive where violated, r = max(0, g)) and their Jacobian
    ``G``, so that a step can foresee which of them it would violate.
    """

    name: str
    goal: bool
    r: np.ndarray
    J: np.ndarray
    g: np.ndarray | None = None
    G: np.ndarray | None = None

    @classmethod
    def one_sided(cls, name: str, g: np.ndarray, G: np.ndarray) -> TermValue:
        on = g > 0
        return cls(name, False, np.where(on, g, 0.0), G * on[:, None], g, G)

    @property
    def potential(self) -> float:
        return 0.5 * float(self.r @ self.r)

    @property
    def force(self) -> np.ndarray:
        return -(self.J.T @ self.r)


class Potentials:
    """All the potentials of ``problem``, evaluated at active parameter values ``x``."""

    def __init__(self, problem: PlacementProblem, rooted: bool = False) -> None:
        """``rooted``: root the figure at a fixed foot (the left when it is fixed, else the
        right) when the pelvis moves (the paper's formulation,
        :mod:`~posplan.solvers.active_kinematics`).
        """
        self.problem = problem
        body = problem.body
        joints: set[int] = set()
        for goal in problem.goals:
            if isinstance(goal, PointGoal):
                joints.add(0 if goal.point == "com" else body.point(goal.point).joint)
            else:
                cv = body.vector(goal.vector)
                joints.update(
                    [cv.joint] if cv.between is None else [body.point(n).joint for n in cv.between]
                )
        for joint, _, _ in problem.feet.values():
            joints.add(joint)
        for joint, _, _, _ in problem.heels.values():
            joints.add(joint)
        for c in problem.constraints:
            if isinstance(c, Region):
                joints.add(body.point(c.point).joint)
            elif isinstance(c, Clearance):
                joints.update(body.point(n).joint for n in c.points)
        self._capsules = {
            id(c): capsule_set(body, c) for c in problem.constraints if isinstance(c, BodyClearance)
        }
        for caps in self._capsules.values():
            joints.update(caps.joints.tolist())
        self.uses_com = problem.support is not None or any(
            isinstance(g, PointGoal) and g.point == "com" for g in problem.goals
        )
        if self.uses_com:
            joints.update(s.joint for s in body.segments)
        moves_root = any(body.dof_joint[body.dof_param == i][0] == 0 for i in problem.active)
        # Rooted at a fixed foot's fixed segment (the foot, or on tiptoe its toes): the
        # left's when it is fixed, else the right's (standing on it while the left steps).
        stance = problem.feet.get("left") or problem.feet.get("right")
        root_foot = stance[0] if rooted and stance is not None and moves_root else None
        self.kin = ActiveKinematics(body, problem.active, problem.seed, joints, root_foot)
        self.n = len(problem.active)
        self._root_slots = [k for k, i in enumerate(problem.active) if i < 6]
        self._targets = {
            id(g): np.asarray(g.target, dtype=float)
            for g in problem.goals
            if isinstance(g, PointGoal)
        }
        # Each fixed foot's sole points as arrays: their joint (repeated), offsets [m] and
        # targets [m], flattened.
        self._feet = [
            (side, np.full(len(offsets), joint), np.asarray(offsets), np.ravel(targets))
            for side, (joint, offsets, targets) in problem.feet.items()
        ]
        self._points: dict[str, tuple[int, np.ndarray]] = {}

    def posture(self, x: np.ndarray) -> np.ndarray:
        """The full posture for active values ``x``; rooted at a foot, the pelvis's
        parameters are those the support leg puts it at.
        """
        if self.kin.root_foot is None:
            return self.problem.posture(x)
        self.kin.update(x)
        x = np.array(x, dtype=float)
        root = self.kin.root_posture()
        for k in self._root_slots:
            x[k] = root[self.problem.active[k]]
        return self.problem.posture(x)

    # -- evaluation -----------------------------------------------------------------------

    def evaluate(self, x: np.ndarray, jacobians: bool = True) -> list[TermValue]:
        """Every potential's residual and, unless ``jacobians`` is false (their Jacobians
        are then zero), its Jacobian at ``x``.
        """
        self.kin.update(x)
        self.kin.want_jacobians = jacobians
        out = [self._goal(g) for g in self.problem.goals]
        w = np.sqrt(HARD)
        for side, joints, offsets, targets in self._feet:
            pts = self.kin.points(joints, offsets)
            r = w * (pts.ravel() - targets)
            J = w * self.kin.point_jacobians(joints, pts).reshape(len(r), self.n)
            out.append(TermValue(f"{side} foot fixed", False, r, J))
        for side, (joint, offset, low, high) in self.problem.heels.items():
            heel = self.kin.point(joint, offset)
            dz = self.kin.point_jacobian(joint, heel)[2]
            g = w * np.array([low - heel[2], heel[2] - high])
            out.append(TermValue.one_sided(f"{side} heel", g, w * np.vstack([-dz, dz])))
        if self.problem.support is not None:
            out.append(self._balance(w))
        if self.kin.root_foot is not None:
            # Rooted at a foot, the pelvis's pitch and roll follow from the leg and are no
            # longer bounded: keep its up vector from pointing below the horizon, which is
            # their ±90° limits.
            up = self.kin.rotation(0)[:, 2]
            G = -self.kin.direction_jacobian(0, up)[2]
            out.append(TermValue.one_sided("joint limits", np.array([-w * up[2]]), w * G[None, :]))
        for c in self.problem.constraints:
            if isinstance(c, Region):
                out.append(self._region(c, w))
            elif isinstance(c, Clearance):
                out.append(self._clearance(c, w))
            elif isinstance(c, BodyClearance):
                g, G = clearance_rows(c, self._capsules[id(c)], self.kin)
                out.append(TermValue.one_sided(c.name, w * g, w * G))
        return out

    def pose_at(self, x: np.ndarray) -> ActivePose:
        """The kinematics at ``x`` in the shape :func:`~posplan.solvers.placement.judge`
        reads, without walking the whole figure.
        """
        self.kin.update(x)
        self.kin.want_jacobians = True
        return ActivePose(self)

    def cost(self, terms: list[TermValue]) -> float:
        return sum(t.potential for t in terms)

    def comfort(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """The comfort objective at active values ``x``: c · C (dimensionless, c the
        :class:`~posplan.solvers.goals.Comfort` weight; 0 without one), its gradient and
        its Hessian's diagonal c/h² over the active parameters (zero on the root's, which
        carry no cost, and on which the kinematics rooted at a foot overwrite anyway).
        """
        n = self.n
        comfort = self.problem.comfort
        if comfort is None:
            return 0.0, np.zeros(n), np.zeros(n)
        scales = comfort_scales(self.problem.body)
        active = list(self.problem.active)
        x = np.asarray(x, dtype=float)
        d = x - scales.n[active]
        w = comfort.weight * np.where(d >= 0.0, scales.w_plus[active], scales.w_minus[active])
        return 0.5 * float(np.sum(w * d * d)), w * d, w

    def _point(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        if name == "com":
            return self.com()
        found = self._points.get(name)
        if found is None:
            cp = self.problem.body.point(name)
            found = self._points[name] = (cp.joint, np.asarray(cp.offset, dtype=float))
        joint, offset = found
        x = self.kin.point(joint, offset)
        return x, self.kin.point_jacobian(joint, x)

    def _goal(self, goal: PointGoal | VectorGoal) -> TermValue:
        w = np.sqrt(goal.weight)
        if isinstance(goal, PointGoal):
            x, J = self._point(goal.point)
            return TermValue(goal.label, True, w * (x - self._targets[id(goal)]), w * J)
        v, J = self.vector(goal.vector)
        d = self._targets.get(id(goal))
        if d is None:  # the unit direction, once per problem
            d = np.asarray(goal.direction, dtype=float)
            d = self._targets[id(goal)] = d / np.linalg.norm(d)
        s = w * VECTOR_SCALE
        return TermValue(goal.label, True, s * (v - d), s * J)

    def vector(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        cv = self.problem.body.vector(name)
        if cv.between is not None:
            (a, ja), (b, jb) = self._point(cv.between[0]), self._point(cv.between[1])
            d = b - a
            length = float(np.linalg.norm(d))
            u = d / length
            return u, (np.eye(3) - np.outer(u, u)) @ (jb - ja) / length
        v = self.kin.rotation(cv.joint) @ np.asarray(cv.direction)
        return v, self.kin.direction_jacobian(cv.joint, v)

    def com(self) -> tuple[np.ndarray, np.ndarray]:
        return self.kin.com()

    def _balance(self, w: float) -> TermValue:
        normals, offsets = self.problem.support  # type: ignore[misc]
        c, J = self.com()
        need = self.problem.balance.margin if self.problem.balance else 0.0
        excess = need + normals @ c[:2] - offsets
        return TermValue.one_sided("balance", w * excess, w * (normals @ J[:2]))

    def _region(self, c: Region, w: float) -> TermValue:
        x, J = self._point(c.point)
        signed, grad = region_signed(c, x)
        return TermValue.one_sided(c.name, np.array([w * signed]), w * (grad @ J)[None, :])

    def _clearance(self, c: Clearance, w: float) -> TermValue:
        pts, jacs = zip(*(self._point(n) for n in c.points))
        d, grad = call_distance(c, np.array(pts))
        radius = np.asarray(c.radius or [0.0] * len(pts))
        short = radius + c.margin - np.asarray(d)
        G = np.array([-(g @ jx) for g, jx in zip(np.asarray(grad), jacs)])
        return TermValue.one_sided(c.name, w * short, w * G)


class ActivePose:
    """Points, vectors and the centre of mass of the posture last evaluated."""

    def __init__(self, pot: Potentials) -> None:
        self.pot = pot

    def point(self, name: str) -> np.ndarray:
        return self.pot._point(name)[0]

    def vector(self, name: str) -> np.ndarray:
        return self.pot.vector(name)[0]

    def com(self) -> np.ndarray:
        return self.pot.com()[0]

    def local_point(self, joint: int, offset: np.ndarray) -> np.ndarray:
        return self.pot.kin.point(joint, np.asarray(offset))


def region_violation(c: Region, x: np.ndarray) -> tuple[float, np.ndarray]:
    """How far [m] point ``x`` is on the wrong side of region ``c`` (0 when it is on the
    right side), and its gradient.
    """
    signed, grad = region_signed(c, x)
    return (signed, grad) if signed > 0 else (0.0, np.zeros(3))


def region_signed(c: Region, x: np.ndarray) -> tuple[float, np.ndarray]:
    """A signed distance [m] of point ``x`` to the wrong side of region ``c``: positive by
    how far it is in the wrong side, negative by how far it is from reaching it (for a box,
    through its nearest face), and the gradient of that distance.
    """
    shape = c.shape
    if isinstance(shape, HalfSpace):
        n = np.asarray(shape.normal, dtype=float)
        length = float(np.linalg.norm(n))
        n = n / length
        signed = float(n @ x) - shape.offset / length
        return (signed, n) if c.keep == "inside" else (-signed, -n)
    assert isinstance(shape, Box)
    lo, hi = np.asarray(shape.lower, dtype=float), np.asarray(shape.upper, dtype=float)
    # Distances inside through each face: x − lo for the lower faces, hi − x for the upper.
    to_faces = np.concatenate([x - lo, hi - x])
    grads = np.vstack([np.eye(3), -np.eye(3)])
    if c.keep == "inside":
        k = int(np.argmin(to_faces))
        return float(-to_faces[k]), -grads[k]
    k = int(np.argmin(to_faces))
    return float(to_faces[k]), grads[k]
