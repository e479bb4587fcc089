"""The figure's segment geometry: capsules for collision and a triangle mesh (paper §2.1).

The paper's figure is "anthropometrically realistic"; its volume here is a set of capsules
(a segment swept by a ball), each fixed in the frame of one joint, sized from the same
anthropometry as the skeleton (``reference/anthropometry.md`` §1–2):

- limbs (upper arm, forearm, thigh, shank, foot) are cylinders of the segment's de Leva mass
  at tissue density, r = √(m / (ρ π L)) (:meth:`Measures.radius_for`); the hand uses the
  whole hand's mass over wrist-to-fingertip for its palm, and the fingers are thin;
- the trunk is one horizontal capsule (along y) per pelvic or vertebral segment, its total
  width the hip width below the navel and the chest width above the xiphoid (linear between),
  and its depth such that the cross-section holds the trunk's mass per unit height;
- the head is a sphere at the ``head`` control point (:func:`~posplan.body.control.head_radius_of`)
  and the neck a capsule from C7 to the skull;
- the feet rest on the ground: in the neutral posture their bottoms touch z = 0.

The capsules of neighbouring segments overlap at the joints, and in the neutral posture a few
others do too (the thighs meet at the crotch, the upper arms press into the chest's sides), so
a self-collision test must skip pairs that overlap in the neutral posture.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from math import pi, sqrt
from typing import TYPE_CHECKING

import numpy as np

from posplan.body.anthropometry import HEEL_BEHIND_ANKLE, TISSUE_DENSITY
from posplan.body.control import head_radius_of
from posplan.body.skeleton import PHALANGES

if TYPE_CHECKING:
    import trimesh

    from posplan.body.kinematics import Pose
    from posplan.body.model import Body

Vec = tuple[float, float, float]
#: The builder's ``add(name, joint, a_world, b_world, radius[, into])``.
Add = Callable[..., None]

#: Finger and thumb radius [fraction of stature]: a proximal phalanx is about 16–18 mm
#: across in an adult (approx.).
FINGER_RADIUS = 0.005
#: The neck's radius as a share of the head's (a neck circumference of about 0.37 m for the
#: median man) (approx.).
NECK_SHARE = 0.5
#: The toes' radius as a share of the foot's: the forefoot thins towards the toe tips (approx.).
TOE_SHARE = 0.6
#: The trunk's vertebral segments, from the pelvis up.
TRUNK_JOINTS = ("Hips", "Spine", *(f"Spine{i}" for i in range(1, 17)))


@dataclass(frozen=True)
class Capsule:
    """A segment ``a``–``b`` swept by a ball of ``radius`` [m], fixed in the frame of
    ``joint``: ``a`` and ``b`` are offsets from the joint's origin in its frame [m] (parallel
    to the world's in the neutral posture, as for control points). A sphere has ``a == b``.
    """

    name: str
    joint: int
    a: Vec
    b: Vec
    radius: float

    @property
    def length(self) -> float:
        """The distance between the two ball centres [m]."""
        return float(np.linalg.norm(np.subtract(self.b, self.a)))


def capsules(body: Body) -> tuple[Capsule, ...]:
    """The figure's capsules: trunk, neck, head, then per side the arm, hand, leg and foot,
    and the fingers last (so that a pose without the hands uses a prefix of them).
    Computed once per body.
    """
    cached = body.__dict__.get("_capsules")
    if cached is None:
        cached = _build(body)
        body.__dict__["_capsules"] = cached
    return cached


def _build(body: Body) -> tuple[Capsule, ...]:
    m = body.measures
    h = m.stature
    pos = body.neutral_positions
    idx = body.joint_index
    out: list[Capsule] = []
    fingers: list[Capsule] = []

    def add(
        name: str,
        joint: str,
        a_world: np.ndarray,
        b_world: np.ndarray,
        radius: float,
        into: list[Capsule] = out,
    ) -> None:
        j = idx[joint]
        a, b = np.asarray(a_world, float) - pos[j], np.asarray(b_world, float) - pos[j]
        into.append(Capsule(name, j, _vec(a), _vec(b), float(radius)))

    def at(joint: str) -> np.ndarray:
        return pos[idx[joint]]

    _trunk(body, add)
    head_r = head_radius_of(body)
    add("neck", "Neck", at("Neck"), at("Head"), NECK_SHARE * head_r)
    head = pos[body.points["head"].joint] + body.points["head"].offset
    add("head", "Head", head, head, head_r)
    foot = m.height("foot_length")
    foot_r = m.radius_for("foot", foot)
    hand_r = m.radius_for("hand", m.length("hand"))
    for side in ("Left", "Right"):
        s = side.lower()
        shoulder, elbow, wrist = at(f"{side}Arm"), at(f"{side}ForeArm"), at(f"{side}Hand")
        arm_r = m.radius_for("upper_arm", float(np.linalg.norm(elbow - shoulder)))
        add(f"{s}_clavicle", f"{side}Shoulder", at(f"{side}Shoulder"), shoulder, arm_r)
        add(f"{s}_upper_arm", f"{side}Arm", shoulder, elbow, arm_r)
        # One capsule on the elbow: pronation turns about the forearm's own axis.
        add(
            f"{s}_forearm",
            f"{side}ForeArm",
            elbow,
            wrist,
            m.radius_for("forearm", float(np.linalg.norm(wrist - elbow))),
        )
        add(f"{s}_hand", f"{side}Hand", wrist, wrist - (0.0, 0.0, m.length("palm")), hand_r)
        hip, knee, ankle = at(f"{side}UpLeg"), at(f"{side}Leg"), at(f"{side}Foot")
        add(
            f"{s}_thigh",
            f"{side}UpLeg",
            hip,
            knee,
            m.radius_for("thigh", float(np.linalg.norm(knee - hip))),
        )
        add(
            f"{s}_shank",
            f"{side}Leg",
            knee,
            ankle,
            m.radius_for("shank", float(np.linalg.norm(ankle - knee))),
        )
        heel_x = ankle[0] - HEEL_BEHIND_ANKLE * foot
        ball = at(f"{side}ToeBase")
        add(
            f"{s}_foot",
            f"{side}Foot",
            (heel_x + foot_r, ankle[1], foot_r),
            (ball[0], ankle[1], foot_r),
            foot_r,
        )
        toe_r = TOE_SHARE * foot_r
        add(
            f"{s}_toes",
            f"{side}ToeBase",
            (ball[0], ankle[1], toe_r),
            (heel_x + foot - toe_r, ankle[1], toe_r),
            toe_r,
        )
        _fingers(body, side, add, fingers, FINGER_RADIUS * h)
    return tuple(out + fingers)


def _trunk(body: Body, add: Add) -> None:
    """One horizontal capsule per pelvic and vertebral segment (see the module docstring).

    A stadium of total width w and depth 2r has the area π r² + 2r (w − 2r); it must hold the
    trunk's mass per height λ at density ρ: (4 − π) r² − 2 w r + λ/ρ = 0, the smaller root.
    The capsule sits at the middle of its segment but never reaches above the suprasternale.
    """
    m = body.measures
    pos, idx = body.neutral_positions, body.joint_index
    lengths = [m.length(s) for s in ("trunk_lower", "trunk_middle", "trunk_upper")]
    trunk_mass = sum(m.segment_mass(s) for s in ("trunk_lower", "trunk_middle", "trunk_upper"))
    area = trunk_mass / sum(lengths) / TISSUE_DENSITY
    hip_z = float(pos[idx["Hips"]][2])
    navel, xiphoid = hip_z + lengths[0], hip_z + lengths[0] + lengths[1]
    top = xiphoid + lengths[2]
    for k, name in enumerate(TRUNK_JOINTS):
        above = TRUNK_JOINTS[k + 1] if k + 1 < len(TRUNK_JOINTS) else "Neck"
        lo, hi = float(pos[idx[name]][2]), float(pos[idx[above]][2])
        mid = 0.5 * (lo + hi)
        share = min(max((mid - navel) / (xiphoid - navel), 0.0), 1.0)
        width = (1.0 - share) * m.height("hip_width") + share * m.height("chest_width")
        r = _stadium_radius(width, area)
        z = min(mid, top - r)
        half = max(0.5 * width - r, 0.0)
        add(f"trunk_{name}", name, (0.0, -half, z), (0.0, half, z), r)


def _stadium_radius(width: float, area: float) -> float:
    """The half-depth r [m] of a stadium of total ``width`` [m] and ``area`` [m²]; a disc
    of that area when the width is too small for any flatter one.
    """
    k = 4.0 - pi
    disc = width * width - k * area
    if disc < 0.0:
        return sqrt(area / pi)
    return min((width - sqrt(disc)) / k, 0.5 * width)


def _fingers(body: Body, side: str, add: Add, into: list[Capsule], radius: float) -> None:
    """A capsule per phalanx, from its joint to the next one; the last phalanx continues the
    previous one's direction at the length ratio of the skeleton's phalanges.
    """
    pos, idx = body.neutral_positions, body.joint_index
    ratio = PHALANGES[2] / PHALANGES[1]
    for finger in ("Thumb", "Index", "Middle", "Ring", "Pinky"):
        names = [f"{side}Hand{finger}{k}" for k in (1, 2, 3)]
        points = [pos[idx[n]] for n in names]
        points.append(points[2] + ratio * (points[2] - points[1]))
        for k, name in enumerate(names):
            add(
                f"{side.lower()}_{finger.lower()}{k + 1}",
                name,
                points[k],
                points[k + 1],
                radius,
                into,
            )


def world_capsules(pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The capsules in the world for ``pose``: end points ``A`` and ``B`` (n × 3) [m] and
    radii ``r`` (n) [m], in the order of :func:`capsules`. The finger capsules are left out
    when the pose was computed without the hands.
    """
    body = pose.body
    joints, a, b, r = _arrays(body)
    n = int(np.count_nonzero(joints < len(pose.positions)))
    j = joints[:n]
    rot, origin = pose.rotations[j], pose.positions[j]
    world_a = origin + np.einsum("nij,nj->ni", rot, a[:n])
    world_b = origin + np.einsum("nij,nj->ni", rot, b[:n])
    return world_a, world_b, r[:n].copy()


def _arrays(body: Body) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    cached = body.__dict__.get("_capsule_arrays")
    if cached is None:
        caps = capsules(body)
        cached = (
            np.array([c.joint for c in caps], dtype=int),
            np.array([c.a for c in caps], dtype=float),
            np.array([c.b for c in caps], dtype=float),
            np.array([c.radius for c in caps], dtype=float),
        )
        for array in cached:
            array.setflags(write=False)
        body.__dict__["_capsule_arrays"] = cached
    return cached


def mesh(pose: Pose, sections: int = 12) -> trimesh.Trimesh:
    """The figure in ``pose`` as one triangle mesh [m], for rendering and export: a
    trimesh capsule (or an icosphere for a sphere) per capsule of :func:`world_capsules`,
    with ``sections`` segments around each and along each end cap, concatenated.
    """
    import trimesh

    parts = []
    for a, b, r in zip(*world_capsules(pose)):
        axis = b - a
        length = float(np.linalg.norm(axis))
        if length < 1e-9:
            part = trimesh.creation.icosphere(subdivisions=2, radius=float(r))
            part.apply_translation(a)
        else:
            part = trimesh.creation.capsule(
                height=length, radius=float(r), count=[sections, sections]
            )
            # Centre it whichever end the trimesh version puts at the origin.
            part.apply_translation(-part.bounds.mean(axis=0))
            transform = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis / length)
            transform[:3, 3] = 0.5 * (a + b)
            part.apply_transform(transform)
        parts.append(part)
    return trimesh.util.concatenate(parts)


def _vec(v: np.ndarray) -> Vec:
    return (float(v[0]), float(v[1]), float(v[2]))


__all__ = ["Capsule", "capsules", "mesh", "world_capsules"]
