"""Segment masses and centres of mass (de Leva 1996, as in ``reference/anthropometry.md`` §2).

Each de Leva segment is fixed in the frame of one joint: a limb segment in its proximal
joint's, a trunk subsegment in the frame of the vertebra whose body holds its centre of mass,
and the head and neck in the head's. The fourteen masses sum to the body mass; the fingers
carry none of their own (the hand's mass includes them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posplan.body.anthropometry import HEEL_BEHIND_ANKLE
from posplan.body.neutral import NeutralFigure


@dataclass(frozen=True)
class Segment:
    """A body segment's ``mass`` [kg] with its centre of mass ``com`` fixed in the frame of
    ``joint`` [m, offset from the joint's origin].
    """

    name: str
    joint: int
    mass: float
    com: tuple[float, float, float]


def mass_segments(body: NeutralFigure) -> tuple[Segment, ...]:
    m = body.measures
    h = m.stature
    pos = body.neutral_positions
    idx = body.joint_index
    out: list[Segment] = []

    def add(name: str, segment: str, joint: str, com_world: np.ndarray) -> None:
        j = idx[joint]
        c = com_world - pos[j]
        out.append(
            Segment(name, j, m.segment_mass(segment), (float(c[0]), float(c[1]), float(c[2])))
        )

    def along(a: np.ndarray, b: np.ndarray, segment: str) -> np.ndarray:
        return a + m.com_fraction(segment) * (b - a)

    # The head and neck, vertex to C7.
    vertex = np.array([0.0, 0.0, h])
    c7 = vertex - (0.0, 0.0, m.length("head"))
    add("head", "head", "Head", along(vertex, c7, "head"))
    # The trunk, from the suprasternale down to the mid hip joint centre.
    top = np.array(
        [
            0.0,
            0.0,
            pos[idx["Hips"]][2]
            + m.length("trunk_lower")
            + m.length("trunk_middle")
            + m.length("trunk_upper"),
        ]
    )
    for name in ("trunk_upper", "trunk_middle", "trunk_lower"):
        bottom = top - (0.0, 0.0, m.length(name))
        com = along(top, bottom, name)
        add(name, name, _vertebra_at(body, float(com[2])), com)
        top = bottom
    for s in ("Left", "Right"):
        shoulder, elbow, wrist = (pos[idx[f"{s}{n}"]] for n in ("Arm", "ForeArm", "Hand"))
        side = s.lower()
        add(f"{side}_upper_arm", "upper_arm", f"{s}Arm", along(shoulder, elbow, "upper_arm"))
        add(f"{side}_forearm", "forearm", f"{s}ForeArm", along(elbow, wrist, "forearm"))
        fingertip = wrist - (0.0, 0.0, m.length("hand"))
        add(f"{side}_hand", "hand", f"{s}Hand", along(wrist, fingertip, "hand"))
        hip, knee, ankle = (pos[idx[f"{s}{n}"]] for n in ("UpLeg", "Leg", "Foot"))
        add(f"{side}_thigh", "thigh", f"{s}UpLeg", along(hip, knee, "thigh"))
        add(f"{side}_shank", "shank", f"{s}Leg", along(knee, ankle, "shank"))
        foot = m.height("foot_length")
        heel = np.array([ankle[0] - HEEL_BEHIND_ANKLE * foot, ankle[1], 0.0])
        toe = heel + (foot, 0.0, 0.0)
        com = along(heel, toe, "foot")
        com[2] = 0.5 * ankle[2]  # the foot's mass lies between the sole and the ankle
        add(f"{side}_foot", "foot", f"{s}Foot", com)
    return tuple(out)


def _vertebra_at(body: NeutralFigure, z: float) -> str:
    """The pelvis or vertebral joint whose segment spans height ``z`` in the neutral posture."""
    best = "Hips"
    for joint in body.joints:
        if (joint.name == "Spine" or joint.name.startswith("Spine")) and (
            body.neutral_positions[body.joint_index[joint.name]][2] <= z
        ):
            best = joint.name
    return best
