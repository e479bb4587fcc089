"""Joint ranges of motion, maximal and comfortable, and the spine's per-level weights.

Degrees, measured from the anatomical neutral posture (0°), from ``reference/anthropometry.md``
§4: maximal ranges are AAOS (1965); comfortable bands come from RULA, REBA, EN 1005-4 /
ISO 11226 and MIL-STD-1472 as the reference tabulates them. Where the reference gives no band,
the comfortable range is the middle half of the maximal range, marked "(approx.)".

Each entry is ``(negative motion, positive motion, maximal (lo, hi), comfortable (lo, hi))``:
the degree of freedom's value is positive in the direction of its name.
"""

from __future__ import annotations

Range = tuple[str, str, tuple[float, float], tuple[float, float]]


def _mid(lo: float, hi: float) -> tuple[float, float]:
    """The middle half of a maximal range, for motions with no published comfort band."""
    return (lo / 2.0, hi / 2.0)


#: Limb degrees of freedom by joint role, in the order the joint applies them.
LIMB_RANGES: dict[str, tuple[Range, ...]] = {
    # Sternoclavicular: not tabulated in the reference (approx., clinical texts).
    "clavicle": (
        ("depression", "elevation", (-10.0, 40.0), (-5.0, 10.0)),
        ("retraction", "protraction", (-25.0, 25.0), (-10.0, 10.0)),
    ),
    # Glenohumeral: RULA upper-arm score 1–2 (20° extension to 45° flexion).
    "shoulder": (
        ("extension", "flexion", (-60.0, 180.0), (-20.0, 45.0)),
        ("adduction", "abduction", (-30.0, 180.0), (0.0, 45.0)),
        ("lateral_rotation", "medial_rotation", (-90.0, 70.0), _mid(-90.0, 70.0)),
    ),
    # RULA/REBA lower-arm score 1 is 60–100° of flexion.
    "elbow": (("extension", "flexion", (0.0, 150.0), (60.0, 100.0)),),
    "forearm": (("supination", "pronation", (-80.0, 80.0), _mid(-80.0, 80.0)),),
    # RULA: wrist within 15° of neutral, deviation near zero.
    "wrist": (
        ("extension", "flexion", (-70.0, 80.0), (-15.0, 15.0)),
        ("ulnar_deviation", "radial_deviation", (-30.0, 20.0), (-5.0, 5.0)),
    ),
    "hip": (
        ("extension", "flexion", (-30.0, 120.0), _mid(-30.0, 120.0)),
        ("adduction", "abduction", (-30.0, 45.0), _mid(-30.0, 45.0)),
        ("lateral_rotation", "medial_rotation", (-45.0, 45.0), _mid(-45.0, 45.0)),
    ),
    # REBA: standing knee flexion 0–30° carries no penalty.
    "knee": (("extension", "flexion", (0.0, 135.0), (0.0, 30.0)),),
    # Ankle complex: ab/adduction is not tabulated (approx.).
    "ankle": (
        ("plantar_flexion", "dorsiflexion", (-50.0, 20.0), _mid(-50.0, 20.0)),
        ("eversion", "inversion", (-15.0, 35.0), _mid(-15.0, 35.0)),
        ("adduction", "abduction", (-20.0, 20.0), _mid(-20.0, 20.0)),
    ),
    # Metatarsophalangeal break: not tabulated (approx.).
    "toe": (("flexion", "extension", (-40.0, 70.0), _mid(-40.0, 70.0)),),
}

#: Finger joints, not tabulated in the reference (approx., clinical texts).
FINGER_RANGES: dict[str, tuple[Range, ...]] = {
    "thumb_cmc": (
        ("extension", "flexion", (-20.0, 50.0), _mid(-20.0, 50.0)),
        ("adduction", "abduction", (-10.0, 60.0), _mid(-10.0, 60.0)),
    ),
    "thumb_mcp": (("extension", "flexion", (0.0, 55.0), _mid(0.0, 55.0)),),
    "thumb_ip": (("extension", "flexion", (-10.0, 80.0), _mid(-10.0, 80.0)),),
    "mcp": (
        ("extension", "flexion", (-20.0, 90.0), _mid(-20.0, 90.0)),
        ("adduction", "abduction", (-20.0, 20.0), _mid(-20.0, 20.0)),
    ),
    "pip": (("extension", "flexion", (0.0, 100.0), _mid(0.0, 100.0)),),
    "dip": (("extension", "flexion", (0.0, 80.0), _mid(0.0, 80.0)),),
}

#: Whole-region spine ranges (AAOS), §4b; comfortable: ISO 11226 / EN 1005-4 "acceptable"
#: zones (trunk flexion 0–20°, bend and twist ≤10°; neck flexion 0–20°, head rotation ±45°).
SPINE_RANGES: dict[str, tuple[Range, ...]] = {
    "thoracolumbar": (
        ("extension", "flexion", (-25.0, 80.0), (0.0, 20.0)),
        ("right_bend", "left_bend", (-35.0, 35.0), (-10.0, 10.0)),
        ("right_rotation", "left_rotation", (-45.0, 45.0), (-10.0, 10.0)),
    ),
    "cervical": (
        ("extension", "flexion", (-45.0, 45.0), (0.0, 20.0)),
        ("right_bend", "left_bend", (-45.0, 45.0), (-10.0, 10.0)),
        ("right_rotation", "left_rotation", (-60.0, 60.0), (-45.0, 45.0)),
    ),
}

#: Representative per-level motion (flex+ext, lateral bend, axial rotation) [deg], White &
#: Panjabi via §4c, from the bottom of each region up. They serve only as relative weights
#: (Monheit & Badler 1991): a region's motion is spread over its levels in these proportions.
THORACOLUMBAR_LEVELS: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("L5-S1", (17, 3, 1)),
    ("L4-L5", (16, 6, 2)),
    ("L3-L4", (15, 8, 2)),
    ("L2-L3", (14, 6, 2)),
    ("L1-L2", (12, 6, 2)),
    ("T12-L1", (12, 8, 2)),
    ("T11-T12", (12, 9, 2)),
    ("T10-T11", (9, 7, 2)),
    ("T9-T10", (6, 6, 4)),
    ("T8-T9", (6, 6, 7)),
    ("T7-T8", (6, 6, 8)),
    ("T6-T7", (5, 6, 8)),
    ("T5-T6", (4, 6, 8.5)),
    ("T4-T5", (4, 6, 8.5)),
    ("T3-T4", (4, 6, 8.5)),
    ("T2-T3", (4, 6, 8.5)),
    ("T1-T2", (4, 6, 8.5)),
)
#: The cervical spine as two joints: the lower cervical levels lumped into ``Neck`` and the
#: upper ones (atlanto-occipital and atlanto-axial) into ``Head``.
CERVICAL_LEVELS: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("C7-T1..C2-C3", (9 + 17 + 20 + 20 + 15 + 10, 4 + 7 + 8 + 11 + 11 + 10, 2 + 6 + 7 + 7 + 7 + 3)),
    ("C1-C2..C0-C1", (20 + 25, 5 + 5, 40 + 5)),
)


def level_weights(
    levels: tuple[tuple[str, tuple[float, float, float]], ...],
) -> list[tuple[float, float, float]]:
    """Each level's share of its region's flexion, bend and rotation; each column sums to 1."""
    totals = [sum(motion[k] for _, motion in levels) for k in range(3)]
    return [tuple(motion[k] / totals[k] for k in range(3)) for _, motion in levels]  # type: ignore[misc]
