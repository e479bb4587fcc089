"""The human figure: skeleton, posture parameters, masses, control points and pivots.

A :class:`Body` is built once from :class:`~posplan.body.anthropometry.Measures` and never
changes; every array it holds is read-only. A *posture* is a vector ``q`` of its posture
parameters (:attr:`Body.params`): the pelvis's world position [m] and yaw, pitch and roll
[rad], three torso angles and three neck angles that the spine spreads over its vertebrae by
fixed weights (Monheit & Badler 1991), and one angle per limb and finger degree of freedom
[rad]. The joint angles are ``θ = B q`` with the constant coupling matrix ``B``
(:attr:`Body.coupling`), so that the planner and the positioners drive the torso with a few
parameters while the model bends like a spine.

Control points and vectors are those of paper §2.1, Tables 1–2; a *pivot* (the paper's pivot
joint, "the base joint of the body linkage that is fixed while the control part is moving")
selects the parameters of the chain between it and the control part (:meth:`Body.chain`).
"""

from __future__ import annotations

from dataclasses import replace
from functools import cached_property

import numpy as np

from posplan.body.anthropometry import BodyError, Measures, measures
from posplan.body.control import ControlPoint, ControlVector, control_points, control_vectors
from posplan.body.masses import Segment, mass_segments
from posplan.body.skeleton import Dof, Joint, ParamSpec, Skeleton, build_skeleton
from posplan.errors import close_names

#: Pivot names of Tables 1–2 and the joint each one means; ``shoulder`` and ``toes`` take
#: the side from the control part or mean both feet.
PIVOTS = {
    "pelvis": "Hips",
    "waist": "Spine",
    "neck": "Neck",
    "left_shoulder": "LeftArm",
    "right_shoulder": "RightArm",
    "left_hip": "LeftUpLeg",
    "right_hip": "RightUpLeg",
    "left_toes": "LeftToeBase",
    "right_toes": "RightToeBase",
    "left_foot": "LeftFoot",
    "right_foot": "RightFoot",
    "toes": "LeftToeBase",
    "feet": "LeftFoot",
}


class Body:
    """An anthropometrically scaled figure (paper §2.1; DESIGN.md §8)."""

    def __init__(self, m: Measures) -> None:
        self.measures = m
        skeleton: Skeleton = build_skeleton(m)
        self.joints: tuple[Joint, ...] = skeleton.joints
        self.params: tuple[ParamSpec, ...] = skeleton.params
        self.joint_index = {j.name: i for i, j in enumerate(self.joints)}
        self.param_index = {p.name: i for i, p in enumerate(self.params)}
        self.parent = _frozen(
            np.array([-1 if j.parent is None else self.joint_index[j.parent] for j in self.joints])
        )
        self.offsets = _frozen(np.array([j.offset for j in self.joints], dtype=float))
        dofs: list[tuple[int, Dof]] = [(i, d) for i, j in enumerate(self.joints) for d in j.dofs]
        self.dofs: tuple[Dof, ...] = tuple(d for _, d in dofs)
        self.dof_joint = _frozen(np.array([i for i, _ in dofs]))
        self.dof_axis = _frozen(np.array([d.axis for _, d in dofs], dtype=float))
        self.dof_is_rotation = _frozen(np.array([d.kind == "rotation" for _, d in dofs]))
        coupling = np.zeros((len(dofs), len(self.params)))
        for k, (_, d) in enumerate(dofs):
            coupling[k, self.param_index[d.param]] = d.weight
        self.coupling = _frozen(coupling)
        #: The posture parameter that drives each degree of freedom.
        self.dof_param = _frozen(np.array([self.param_index[d.param] for _, d in dofs]))
        self.lower = _frozen(np.array([p.limits[0] for p in self.params]))
        self.upper = _frozen(np.array([p.limits[1] for p in self.params]))
        self.comfort_lower = _frozen(np.array([p.comfortable[0] for p in self.params]))
        self.comfort_upper = _frozen(np.array([p.comfortable[1] for p in self.params]))
        #: Joints of the body proper; the finger joints come after them.
        self.body_joints = sum(1 for j in self.joints if not j.hand)
        self.neutral_positions = _frozen(self._neutral_positions())
        self.segments: tuple[Segment, ...] = _normalised(mass_segments(self), m.mass)
        self.points: dict[str, ControlPoint] = control_points(self)
        self.vectors: dict[str, ControlVector] = control_vectors(self)

    # -- postures -------------------------------------------------------------------------

    def neutral(self) -> np.ndarray:
        """The neutral standing posture: heels on the ground, arms hanging, facing +x."""
        return np.array([p.neutral for p in self.params])

    def joint_angles(self, q: np.ndarray) -> np.ndarray:
        """Every degree of freedom's value, ``θ = B q`` [rad or m]."""
        return self.coupling @ q

    def within_limits(self, q: np.ndarray, comfortable: bool = False, tol: float = 1e-9) -> bool:
        lo, hi = (
            (self.comfort_lower, self.comfort_upper) if comfortable else (self.lower, self.upper)
        )
        return bool(np.all(q >= lo - tol) and np.all(q <= hi + tol))

    @property
    def total_mass(self) -> float:
        return float(sum(s.mass for s in self.segments))

    def dof_count(self, hands: bool) -> int:
        """Joint degrees of freedom, the root's six excluded (as the paper counts them)."""
        return sum(
            len(j.dofs) for j in self.joints if j.parent is not None and (hands or not j.hand)
        )

    # -- names ----------------------------------------------------------------------------

    def joint(self, name: str) -> int:
        try:
            return self.joint_index[name]
        except KeyError:
            raise BodyError(_unknown("joint", name, self.joint_index)) from None

    def point(self, name: str) -> ControlPoint:
        try:
            return self.points[name]
        except KeyError:
            raise BodyError(_unknown("control point", name, self.points)) from None

    def vector(self, name: str) -> ControlVector:
        try:
            return self.vectors[name]
        except KeyError:
            raise BodyError(_unknown("control vector", name, self.vectors)) from None

    def pivot_joint(self, pivot: str, part_joint: int) -> int:
        """The joint a pivot name means for a control part on ``part_joint``: a name of
        :data:`PIVOTS`, ``shoulder`` (the part's own side) or a joint name.
        """
        if pivot == "shoulder":
            side = "Right" if self.joints[part_joint].name.startswith("Right") else "Left"
            return self.joint_index[f"{side}Arm"]
        if pivot in PIVOTS:
            return self.joint_index[PIVOTS[pivot]]
        if pivot in self.joint_index:
            return self.joint_index[pivot]
        raise BodyError(_unknown("pivot", pivot, [*PIVOTS, "shoulder"]))

    # -- chains ---------------------------------------------------------------------------

    @cached_property
    def ancestors(self) -> tuple[frozenset[int], ...]:
        """For each joint, itself and every joint above it."""
        out: list[frozenset[int]] = []
        for i, parent in enumerate(self.parent):
            out.append(frozenset({i}) | (out[parent] if parent >= 0 else frozenset()))
        return tuple(out)

    def chain(self, part_joint: int, pivot_joint: int) -> list[int]:
        """Indices of the posture parameters that move a control part on ``part_joint`` with
        respect to ``pivot_joint``: the degrees of freedom of the pivot and of the joints
        between it and the part that lie above the part. When the chain runs through the
        pelvis (a pivot on the feet), the pelvis moves freely and both legs join so that the
        feet can stay where they are.
        """
        above_part = self.ancestors[part_joint]
        if pivot_joint in above_part:
            joints = {j for j in above_part if pivot_joint in self.ancestors[j]}
            joints.discard(0)  # the pelvis pivot fixes the root
        else:
            joints = (above_part | self.ancestors[pivot_joint]) - {pivot_joint}
            joints |= self._leg_joints
            joints = {j for j in joints if self.joints[j].name not in _TOE_JOINTS}
        return self._params_of(joints)

    @cached_property
    def _leg_joints(self) -> frozenset[int]:
        names = [f"{s}{p}" for s in ("Left", "Right") for p in ("UpLeg", "Leg", "Foot")]
        return frozenset([0, *(self.joint_index[n] for n in names)])

    def _params_of(self, joints: set[int] | frozenset[int]) -> list[int]:
        return sorted({int(self.dof_param[k]) for k, j in enumerate(self.dof_joint) if j in joints})

    def _neutral_positions(self) -> np.ndarray:
        pos = np.zeros((len(self.joints), 3))
        root = self.params
        pos[0] = [root[0].neutral, root[1].neutral, root[2].neutral]
        for i in range(1, len(self.joints)):
            pos[i] = pos[self.parent[i]] + self.offsets[i]
        return pos


_TOE_JOINTS = ("LeftToeBase", "RightToeBase")


def build_body(
    stature: float | None = None,
    mass: float | None = None,
    sex: str = "male",
    percentile: float | None = None,
) -> Body:
    """A :class:`Body` from stature [m], mass [kg] and sex, or from a population percentile
    (ANSUR II); see :func:`~posplan.body.anthropometry.measures` for the defaults and errors.
    """
    return Body(measures(stature, mass, sex, percentile))


def _normalised(segments: tuple[Segment, ...], mass: float) -> tuple[Segment, ...]:
    """The segments with their masses scaled to sum to ``mass`` [kg]: de Leva's rounded
    female percentages sum to 99.99 %, not 100 %.
    """
    scale = mass / sum(s.mass for s in segments)
    return tuple(replace(s, mass=s.mass * scale) for s in segments)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _unknown(kind: str, name: str, known: object) -> str:
    names = list(known)  # type: ignore[call-overload]
    close = close_names(str(name), names)
    hint = f"; did you mean {close[0]!r}?" if close else f"; known: {', '.join(names[:12])}"
    return f"unknown {kind} {name!r}{hint}"
