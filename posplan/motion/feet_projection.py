"""Postures projected onto the standing feet (paper §3.3: the feet fixed on the ground; the
constraint a whole-figure joint-space path keeps, :mod:`posplan.motion.whole_body_path`).

:class:`FeetProjection` moves a posture onto its feet planted by a few Gauss–Newton steps of
the feet's constraint rows (three sole points a foot, where the feet stand), over the
pelvis's and the legs' parameters, the least-norm step each time (a parameter a step would take
past its limit stops on it): the rest of the figure keeps its values, and a posture whose feet
already stand is left as it is.

Given a support polygon and a least margin, the projection also keeps the centre of mass that
far inside it (§3.3), as a person bending forward puts the hips back: each edge the centre of
mass is too near adds the row of its distance inside, and the pelvis and the legs move it in
with the feet where they stand.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from posplan.body import Body, Pose
from posplan.body.balance import halfplanes
from posplan.motion.joint_path import JointPathError
from posplan.solvers.goals import Balance, FeetFixed, PointGoal
from posplan.solvers.potentials import Potentials
from posplan.solvers.problem import ProblemError, placement_problem

__all__ = ["FEET_TOLERANCE", "FeetProjection"]

#: How far [m] a sole point of a planted foot may be from where it stands on a path.
FEET_TOLERANCE = 2e-4
#: Gauss–Newton steps a projection onto the feet fixed may take.
PROJECTION_STEPS = 8
#: How far [m] the centre of mass may fall short of the margin asked of a projection; a
#: step aims this much beyond it.
BALANCE_SLACK = 2e-4


class FeetProjection:
    """Projection of the figure ``body`` onto its feet planted: the parameters ``params`` of
    a posture (the rest as in ``base_q``) moved, by Gauss–Newton on the feet's constraint rows
    over the pelvis's and the legs' parameters, until every sole point of each foot in
    ``anchors`` ((3, 3) [m] a side; by default where ``base_q`` stands them) is within
    :data:`FEET_TOLERANCE` of its place; with ``polygon`` ((k, 2) [m], counter-clockwise),
    the centre of mass kept the margin asked of a call inside it (module docstring).
    """

    def __init__(
        self,
        body: Body,
        base_q: np.ndarray,
        params: list[int],
        anchors: Mapping[str, np.ndarray] | None = None,
        polygon: np.ndarray | None = None,
    ) -> None:
        self.body, self.params = body, list(params)
        self.base = np.array(base_q, dtype=float)
        pelvis = Pose(body, self.base, hands=False).point("pelvis")
        self._edges = None if polygon is None else halfplanes(np.asarray(polygon, dtype=float))
        try:
            problem = placement_problem(
                body,
                [PointGoal("pelvis", tuple(float(v) for v in pelvis))],
                [FeetFixed(), *([Balance()] if polygon is not None else [])],
                active=self.params,
                seed=self.base,
            )
        except ProblemError as exc:
            raise JointPathError(f"the feet cannot be planted: {exc}") from exc
        self.lower, self.upper = np.array(problem.lower), np.array(problem.upper)
        self.feet = [
            (joint, offsets, np.asarray((anchors or {}).get(side, targets), dtype=float).ravel())
            for side, (joint, offsets, targets) in problem.feet.items()
        ]
        self._kin = Potentials(problem).kin
        names = [body.params[i].name.split(".")[0] for i in self.params]
        self._legs = [
            k for k, n in enumerate(names) if n == "Hips" or n.endswith(("UpLeg", "Leg", "Foot"))
        ]

    def residual(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The sole points' offsets from their places (18,) [m] at ``x``, and their Jacobian
        over the pelvis's and the legs' parameters.
        """
        self._kin.update(x)
        rows, jac = [], []
        for joint, offsets, targets in self.feet:
            points = [self._kin.point(joint, o) for o in offsets]
            rows.append(np.concatenate(points) - targets)
            jac += [self._kin.point_jacobian(joint, p)[:, self._legs] for p in points]
        return np.concatenate(rows), np.vstack(jac)

    def __call__(self, x: np.ndarray, balance: float | None = None) -> np.ndarray | None:
        """``x`` with the feet planted (a new array), and with a ``balance`` margin [m] the
        centre of mass at least that far inside the polygon (less :data:`BALANCE_SLACK`); None
        when a few steps do not do it or the result leaves the joint limits. A leg's
        parameter that a step would take past its limit stops on it and moves no more (a deep
        squat's knee on its limit stays there while the others plant the feet).
        """
        x = np.array(x, dtype=float)
        legs = np.array(self._legs)
        low, high = self.lower[legs], self.upper[legs]
        free = np.ones(len(legs), dtype=bool)
        for _ in range(PROJECTION_STEPS + 1):
            r, J = self.residual(x)
            rows, jac = [r], [J]
            if balance is not None and self._edges is not None:
                normal, offset = self._edges
                com, com_jac = self._kin.com()
                inside = offset - normal @ com[:2]
                short = inside < balance - BALANCE_SLACK
                if np.any(short):
                    rows.append(balance + BALANCE_SLACK - inside[short])
                    jac.append(normal[short] @ com_jac[:2][:, self._legs])
            if len(rows) == 1 and float(np.max(np.abs(r))) <= FEET_TOLERANCE:
                inside_limits = np.all(x >= self.lower - 1e-9) and np.all(x <= self.upper + 1e-9)
                return x if inside_limits else None
            if not np.any(free):
                return None
            A, b = np.vstack(jac), -np.concatenate(rows)
            step = np.zeros(len(legs))
            step[free], *_ = np.linalg.lstsq(A[:, free], b, rcond=1e-8)
            moved = x[legs] + step
            within = np.clip(moved, np.minimum(low, x[legs]), np.maximum(high, x[legs]))
            free &= within == moved
            x[legs] = within
        return None

    def posture(self, x: np.ndarray) -> np.ndarray:
        """The whole posture with the path's parameters at ``x``."""
        q = self.base.copy()
        q[self.params] = x
        return q
