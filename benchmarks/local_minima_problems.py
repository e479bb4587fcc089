"""The §3.3 problem set for ``benchmarks/ik.py``: bend the pelvis forward while lowering it,
feet fixed (paper §3.3).

"Bending the pelvis forwards conflicts with moving the pelvis down. Bending the pelvis
requires the knee joint to be extended, while the lowering the pelvis requires the knee joint
to be bended." Each problem asks, from the neutral standing posture, for the pelvis at a lower
point and the pelvis vector tilted forward, moving only the pelvis and the legs with both feet
fixed. Every target is reachable by construction: it is the pelvis placement of a symmetric
squat-and-bend posture (ankle dorsiflexion, knee flexion, hip flexion) in the sagittal plane.

Plain weighted-sum descent from the straight-kneed start often leaves the knee at its
extension limit, where the two potentials' knee forces cancel; the remedy lets the knee serve
the lowering and the hip the bending. ``benchmarks/ik.py`` measures the remedy on this set;
``tests/solvers/test_scipy_ik.py`` checks it (through ``tests/helpers/benchmark_sets.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import cos, radians, sin

import numpy as np

from posplan.body import Body, Pose
from posplan.solvers.goals import FeetFixed, JointLimits, PointGoal, VectorGoal
from posplan.solvers.problem import PlacementProblem, placement_problem

#: The chain that moves: the pelvis and both legs (the paper's ankle, knee and hip).
PELVIS_AND_LEGS = (
    "Hips",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
)

#: Ranges of the generating postures [deg]: ankle dorsiflexion, knee and hip flexion.
ANKLE, KNEE, HIP = (0.0, 15.0), (20.0, 60.0), (40.0, 90.0)


@dataclass(frozen=True)
class SquatBend:
    """A generating posture [rad] and the pelvis placement it gives (position [m], the pelvis
    vector's forward tilt from vertical [rad]).
    """

    ankle: float
    knee: float
    hip: float
    pelvis: tuple[float, float, float]
    tilt: float


def squat_bend(body: Body, ankle: float, knee: float, hip: float) -> SquatBend:
    """The pelvis placement of a symmetric posture with both feet flat where they stand:
    the shank leans forward by the ankle angle, the thigh back by the knee angle, and the
    pelvis turns forward on the thigh by the hip angle.
    """
    pose = Pose(body, body.neutral(), hands=False)
    idx = body.joint_index
    ankle_at = pose.positions[idx["LeftFoot"]]
    knee_at = pose.positions[idx["LeftLeg"]]
    pelvis_at = pose.positions[idx["Hips"]]
    shank, thigh = knee_at[2] - ankle_at[2], pelvis_at[2] - knee_at[2]
    kx, kz = shank * sin(ankle), ankle_at[2] + shank * cos(ankle)
    px, pz = kx + thigh * sin(ankle - knee), kz + thigh * cos(ankle - knee)
    return SquatBend(ankle, knee, hip, (px, 0.0, pz), ankle - knee + hip)


def problems(body: Body, count: int = 40, seed: int = 3) -> list[PlacementProblem]:
    """``count`` problems of the set, drawn with a fixed seed from :data:`ANKLE`,
    :data:`KNEE` and :data:`HIP`.
    """
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        angles = [radians(rng.uniform(*r)) for r in (ANKLE, KNEE, HIP)]
        out.append(problem_for(body, squat_bend(body, *angles)))
    return out


def problem_for(body: Body, target: SquatBend) -> PlacementProblem:
    """The placement problem that asks for ``target``'s pelvis placement."""
    direction = (sin(target.tilt), 0.0, cos(target.tilt))
    goals = [
        PointGoal("pelvis", target.pelvis, pivot="toes", name="lower the pelvis"),
        VectorGoal("pelvis_vector", direction, pivot="toes", name="bend the pelvis"),
    ]
    return placement_problem(
        body, goals, [FeetFixed(), JointLimits()], active=list(PELVIS_AND_LEGS)
    )
