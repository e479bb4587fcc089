"""The joint hierarchy of the figure: names, parents, offsets, degrees of freedom and ranges.

The skeleton is at least as rich as the paper's (§2.1: 36 joints, 88 degrees of freedom not
counting the hands). It follows ``reference/anthropometry.md`` §7: a Hips-rooted tree (the
way BVH and glTF store a rig), 17 thoracolumbar vertebral joints (Monheit & Badler 1991)
named ``Spine``, ``Spine1`` … ``Spine16`` from L5–S1 up, the cervical spine as ``Neck``
(C7–T1 to C2–C3) and ``Head`` (C1–C2 and C0–C1), and the limb joints under HumanIK names
(``LeftShoulder`` is the clavicle, ``LeftArm`` the glenohumeral joint). Each hand has 15
finger joints (``LeftHandIndex1`` …).

Frames: x forward, y to the figure's left, z up; in the neutral standing posture every joint
frame is parallel to the world's, the heels on the ground (z = 0) and the pelvis above the
origin. Offsets are from the parent joint in that posture [m]. Each rotational degree of
freedom turns about a signed axis of its joint frame, chosen so that the value is positive in
the direction of its name (``flexion`` > 0 flexes).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import radians

from posplan.body.anthropometry import (
    BALL_OF_FOOT,
    HEEL_BEHIND_ANKLE,
    HIP_HALF_WIDTH,
    SHOULDER_HALF_WIDTH,
    Measures,
)
from posplan.body.ranges import (
    CERVICAL_LEVELS,
    FINGER_RANGES,
    LIMB_RANGES,
    SPINE_RANGES,
    THORACOLUMBAR_LEVELS,
    Range,
    level_weights,
)

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class Dof:
    """One degree of freedom of a joint.

    ``kind`` is ``"rotation"`` (about ``axis``, [rad]) or ``"translation"`` (along ``axis``,
    [m]). ``param`` names the posture parameter that drives it and ``weight`` the share it
    takes: a vertebra's flexion is ``weight × torso.flexion``; an ordinary joint's degree of
    freedom is its own parameter with weight 1.
    """

    name: str
    negative: str
    axis: Vec
    kind: str
    param: str
    weight: float = 1.0


@dataclass(frozen=True)
class ParamSpec:
    """A posture parameter: what the positioners vary.

    ``limits`` and ``comfortable`` are (lo, hi) in [rad] (or [m] for the root's translation);
    ``neutral`` is its value in the neutral standing posture.
    """

    name: str
    kind: str
    limits: tuple[float, float]
    comfortable: tuple[float, float]
    neutral: float = 0.0


@dataclass(frozen=True)
class Joint:
    """A joint: ``name`` (animation convention), ``parent`` (``None`` for the root),
    ``offset`` from the parent joint in the neutral posture [m], its degrees of freedom in the
    order they apply, the anatomical ``label`` and whether it belongs to a ``hand``.
    """

    name: str
    parent: str | None
    offset: Vec
    dofs: tuple[Dof, ...]
    label: str
    hand: bool = False


def mirror(axis: Vec) -> Vec:
    """The right side's axis for a left side's: the reflection y → −y turns a rotation about
    ``a`` into one about ``−M a``.
    """
    return (-axis[0], axis[1], -axis[2])


#: Left-side rotation axes of each limb role, in the order of :data:`LIMB_RANGES`.
LEFT_AXES: dict[str, tuple[Vec, ...]] = {
    "clavicle": ((1, 0, 0), (0, 0, -1)),
    "shoulder": ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
    "elbow": ((0, -1, 0),),
    "forearm": ((0, 0, -1),),
    "wrist": ((-1, 0, 0), (0, -1, 0)),
    "hip": ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
    "knee": ((0, 1, 0),),
    "ankle": ((0, -1, 0), (-1, 0, 0), (0, 0, 1)),
    "toe": ((0, -1, 0),),
    "thumb_cmc": ((-1, 0, 0), (0, -1, 0)),
    "thumb_mcp": ((-1, 0, 0),),
    "thumb_ip": ((-1, 0, 0),),
    "mcp": ((-1, 0, 0), (0, -1, 0)),
    "pip": ((-1, 0, 0),),
    "dip": ((-1, 0, 0),),
}
#: The spine's axes: flexion bends forward, bend and rotation go to the left.
SPINE_AXES: tuple[Vec, ...] = ((0, 1, 0), (-1, 0, 0), (0, 0, 1))


@dataclass(frozen=True)
class Skeleton:
    """The joints in topological order (every parent before its children, the hands last)
    and the posture parameters that drive them.
    """

    joints: tuple[Joint, ...]
    params: tuple[ParamSpec, ...]


class _Builder:
    def __init__(self) -> None:
        self.joints: list[Joint] = []
        self.params: dict[str, ParamSpec] = {}

    def limb(
        self,
        name: str,
        parent: str,
        offset: Vec,
        role: str,
        side: int,
        label: str,
        hand: bool = False,
    ) -> None:
        ranges = {**LIMB_RANGES, **FINGER_RANGES}[role]
        axes = [a if side > 0 else mirror(a) for a in LEFT_AXES[role]]
        dofs = []
        for (neg, pos, limits, comfort), axis in zip(ranges, axes):
            param = f"{name}.{pos}"
            dofs.append(Dof(pos, neg, _f(axis), "rotation", param))
            self.params[param] = ParamSpec(param, "rotation", _rad(limits), _rad(comfort))
        self.joints.append(Joint(name, parent, offset, tuple(dofs), label, hand))

    def region(self, region: str, prefix: str) -> None:
        for _neg, pos, limits, comfort in SPINE_RANGES[region]:
            param = f"{prefix}.{pos}"
            self.params[param] = ParamSpec(param, "rotation", _rad(limits), _rad(comfort))

    def vertebra(
        self,
        name: str,
        parent: str,
        offset: Vec,
        prefix: str,
        region: str,
        weights: tuple[float, float, float],
        label: str,
    ) -> None:
        dofs = tuple(
            Dof(pos, neg, _f(axis), "rotation", f"{prefix}.{pos}", w)
            for (neg, pos, _, _), axis, w in zip(SPINE_RANGES[region], SPINE_AXES, weights)
        )
        self.joints.append(Joint(name, parent, offset, dofs, label))


def build_skeleton(m: Measures) -> Skeleton:
    """The skeleton of a figure with measures ``m`` (paper §2.1; anthropometry §1, §4, §7)."""
    h = m.stature
    b = _Builder()
    hip_z = m.height("hip")
    _root(b, hip_z)

    # Thoracolumbar spine: L5–S1 a little above the hip joints, T1–T2 just below the neck;
    # a lumbar body is 1.4 times as tall as a thoracic one.
    b.region("thoracolumbar", "torso")
    b.region("cervical", "neck")
    spine_base, neck_z = 0.565 * h, 0.850 * h
    thoracic_gap = (neck_z - spine_base) / (5 * 1.4 + 12)
    parent, z = "Hips", hip_z
    tl_weights = level_weights(THORACOLUMBAR_LEVELS)
    for i, ((label, _), w) in enumerate(zip(THORACOLUMBAR_LEVELS, tl_weights)):
        level_z = spine_base if i == 0 else z + (1.4 if i <= 5 else 1.0) * thoracic_gap
        name = "Spine" if i == 0 else f"Spine{i}"
        b.vertebra(name, parent, (0.0, 0.0, level_z - z), "torso", "thoracolumbar", w, label)
        parent, z = name, level_z
    c_weights = level_weights(CERVICAL_LEVELS)
    head_z = 0.915 * h
    b.vertebra(
        "Neck",
        parent,
        (0.0, 0.0, neck_z - z),
        "neck",
        "cervical",
        c_weights[0],
        CERVICAL_LEVELS[0][0],
    )
    b.vertebra(
        "Head",
        "Neck",
        (0.0, 0.0, head_z - neck_z),
        "neck",
        "cervical",
        c_weights[1],
        CERVICAL_LEVELS[1][0],
    )

    for side, sname in ((1, "Left"), (-1, "Right")):
        _arm(b, m, side, sname, parent, z)
        _leg(b, m, side, sname)
    for side, sname in ((1, "Left"), (-1, "Right")):
        _fingers(b, m, side, sname)
    return Skeleton(tuple(b.joints), tuple(b.params.values()))


def _root(b: _Builder, hip_z: float) -> None:
    """The pelvis: the root, free in the world (three translations, then yaw, pitch, roll)."""
    big = 1.0e3
    dofs = []
    for axis_name, axis, neutral in (
        ("x", (1, 0, 0), 0.0),
        ("y", (0, 1, 0), 0.0),
        ("z", (0, 0, 1), hip_z),
    ):
        param = f"Hips.{axis_name}"
        dofs.append(Dof(axis_name, axis_name, _f(axis), "translation", param))
        b.params[param] = ParamSpec(param, "translation", (-big, big), (-big, big), neutral)
    for name, axis, limit in (
        ("yaw", (0, 0, 1), 360.0),
        ("pitch", (0, 1, 0), 90.0),
        ("roll", (1, 0, 0), 90.0),
    ):
        param = f"Hips.{name}"
        dofs.append(Dof(name, name, _f(axis), "rotation", param))
        b.params[param] = ParamSpec(param, "rotation", _rad((-limit, limit)), _rad((-limit, limit)))
    b.joints.append(Joint("Hips", None, (0.0, 0.0, 0.0), tuple(dofs), "pelvis"))


def _arm(b: _Builder, m: Measures, side: int, s: str, thorax: str, thorax_z: float) -> None:
    h = m.stature
    sc = (0.040 * h, side * 0.012 * h, 0.830 * h)
    gh = (0.0, side * SHOULDER_HALF_WIDTH * h, m.height("shoulder"))
    b.limb(
        f"{s}Shoulder",
        thorax,
        (sc[0], sc[1], sc[2] - thorax_z),
        "clavicle",
        side,
        "sternoclavicular",
    )
    b.limb(f"{s}Arm", f"{s}Shoulder", _sub(gh, sc), "shoulder", side, "glenohumeral")
    b.limb(f"{s}ForeArm", f"{s}Arm", (0.0, 0.0, -m.length("upper_arm")), "elbow", side, "elbow")
    half = m.length("forearm") / 2.0
    b.limb(f"{s}ForeArmRoll", f"{s}ForeArm", (0.0, 0.0, -half), "forearm", side, "radio-ulnar")
    b.limb(f"{s}Hand", f"{s}ForeArmRoll", (0.0, 0.0, -half), "wrist", side, "wrist")


def _leg(b: _Builder, m: Measures, side: int, s: str) -> None:
    h = m.stature
    hip_z, knee_z, ankle_z = m.height("hip"), m.height("knee"), m.height("ankle")
    foot = m.height("foot_length")
    b.limb(f"{s}UpLeg", "Hips", (0.0, side * HIP_HALF_WIDTH * h, 0.0), "hip", side, "hip")
    b.limb(f"{s}Leg", f"{s}UpLeg", (0.0, 0.0, knee_z - hip_z), "knee", side, "knee")
    b.limb(f"{s}Foot", f"{s}Leg", (0.0, 0.0, ankle_z - knee_z), "ankle", side, "ankle")
    ball_x = (BALL_OF_FOOT - HEEL_BEHIND_ANKLE) * foot
    b.limb(f"{s}ToeBase", f"{s}Foot", (ball_x, 0.0, -ankle_z), "toe", side, "metatarsophalangeal")


#: Finger knuckle positions across the palm [fraction of stature, forward of the wrist] and
#: lengths relative to the middle finger (approx.).
FINGERS = (
    ("Index", 0.011, 0.95),
    ("Middle", 0.004, 1.0),
    ("Ring", -0.004, 0.93),
    ("Pinky", -0.011, 0.75),
)
PHALANGES = (0.45, 0.30, 0.25)


def _fingers(b: _Builder, m: Measures, side: int, s: str) -> None:
    h = m.stature
    hand, palm = f"{s}Hand", m.length("palm")
    finger = m.length("hand") - palm
    for fname, across, scale in FINGERS:
        parent, offset = hand, (across * h, 0.0, -palm)
        for k, (role, share) in enumerate(zip(("mcp", "pip", "dip"), PHALANGES)):
            name = f"{hand}{fname}{k + 1}"
            b.limb(name, parent, offset, role, side, f"{fname.lower()} {role}", hand=True)
            parent, offset = name, (0.0, 0.0, -share * finger * scale)
    parent, offset = hand, (0.012 * h, 0.0, -0.012 * h)
    for k, (role, length) in enumerate(
        (("thumb_cmc", 0.026), ("thumb_mcp", 0.018), ("thumb_ip", 0.016))
    ):
        name = f"{hand}Thumb{k + 1}"
        b.limb(name, parent, offset, role, side, role.replace("_", " "), hand=True)
        parent, offset = name, (0.7 * length * h, 0.0, -0.7 * length * h)


def _sub(a: Vec, c: Vec) -> Vec:
    return (a[0] - c[0], a[1] - c[1], a[2] - c[2])


def _f(axis: tuple[int, int, int] | Vec) -> Vec:
    return (float(axis[0]), float(axis[1]), float(axis[2]))


def _rad(pair: tuple[float, float]) -> tuple[float, float]:
    return (radians(pair[0]), radians(pair[1]))


__all__ = ["Dof", "Joint", "ParamSpec", "Range", "Skeleton", "build_skeleton", "mirror"]
