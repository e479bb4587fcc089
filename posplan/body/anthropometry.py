"""Anthropometry: segment lengths, masses and centres of mass from stature, mass and sex.

The figure of paper §2.1 is "anthropometrically realistic"; its proportions come from
``reference/anthropometry.md``: landmark heights and limb lengths as fractions of stature
(Drillis & Contini via Winter Fig. 4.1, de Leva 1996 Table 4 for joint-centre limb lengths),
segment masses and centre-of-mass locations (de Leva 1996), and stature and mass percentiles
(ANSUR II). Every length here is in metres, every mass in kilograms.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import isfinite, sqrt
from statistics import NormalDist

from posplan.errors import PosplanError

SEXES = ("male", "female")

#: ANSUR II stature and body mass, mean and SD: (stature [m], SD [m], mass [kg], SD [kg]).
ANSUR_II = {
    "male": (1.756, 0.0686, 85.5, 14.2),
    "female": (1.628, 0.0642, 67.8, 11.0),
}

#: Landmark heights and widths as fractions of stature, sex-neutral (Drillis & Contini).
HEIGHTS = {
    "eye": 0.936,
    "shoulder": 0.818,
    "hip": 0.530,
    "knee": 0.285,
    "ankle": 0.039,
    "foot_length": 0.152,
    "foot_breadth": 0.055,
    "chest_width": 0.174,
    "hip_width": 0.191,
}

#: Joint-centre limb lengths as fractions of stature (de Leva 1996), male / female.
LIMBS = {
    "upper_arm": (0.162, 0.159),
    "forearm": (0.155, 0.152),
    "hand": (0.108, 0.098),  # wrist JC to middle fingertip
    "palm": (0.050, 0.045),  # wrist JC to 3rd metacarpal head
    "trunk_upper": (0.098, 0.082),  # suprasternale to xiphoid
    "trunk_middle": (0.124, 0.118),  # xiphoid to navel
    "trunk_lower": (0.084, 0.105),  # navel to mid hip JC
    "head": (0.140, 0.140),  # vertex to C7
}

#: Segment mass [% of body mass] and centre of mass [% of length from the proximal or cranial
#: end], de Leva 1996 Table 4, male / female.
MASS_PERCENT = {
    "head": (6.94, 6.68),
    "trunk_upper": (15.96, 15.45),
    "trunk_middle": (16.33, 14.65),
    "trunk_lower": (11.17, 12.47),
    "upper_arm": (2.71, 2.55),
    "forearm": (1.62, 1.38),
    "hand": (0.61, 0.56),
    "thigh": (14.16, 14.78),
    "shank": (4.33, 4.81),
    "foot": (1.37, 1.29),
}
COM_PERCENT = {
    "head": (50.02, 48.41),  # vertex to C7
    "trunk_upper": (29.99, 20.77),
    "trunk_middle": (45.02, 45.12),
    "trunk_lower": (61.15, 49.20),
    "upper_arm": (57.72, 57.54),
    "forearm": (45.74, 45.59),
    "hand": (36.24, 34.27),  # wrist JC to middle fingertip
    "thigh": (40.95, 36.12),
    "shank": (44.59, 44.16),
    "foot": (44.15, 40.14),  # heel to toe tip
}

#: Half the distance between the two hip joint centres, as a fraction of stature: each hip
#: joint centre lies about 36 % of the inter-ASIS width from the midline (Bell et al. 1990),
#: 0.09–0.10 H apart in all.
HIP_HALF_WIDTH = 0.048
#: Glenohumeral joint centre from the midline [fraction of stature]: skin biacromial breadth is
#: 0.237 H (M) / 0.224 H (F) and the joint centre lies inside the acromion; 0.088 H makes the
#: arm span of the joint-centre limbs 1.03 H (M) / 0.99 H (F), as ANSUR II measures it (1.03 H).
SHOULDER_HALF_WIDTH = 0.088
#: Ball of the foot (1st metatarsal head) from the heel [fraction of foot length], ANSUR II.
BALL_OF_FOOT = 0.741
#: Heel behind the ankle joint centre [fraction of foot length] (approx.).
HEEL_BEHIND_ANKLE = 0.22
#: Mean tissue density used to turn segment masses into capsule radii [kg/m³] (approx.).
TISSUE_DENSITY = 1050.0


@dataclass(frozen=True)
class Measures:
    """The measures a figure is built from.

    ``stature`` [m] and ``mass`` [kg]; ``sex`` is ``"male"`` or ``"female"`` and selects the
    de Leva columns; ``percentile`` is set when the figure came from the percentile shortcut.
    """

    stature: float
    mass: float
    sex: str
    percentile: float | None = None

    @property
    def _column(self) -> int:
        return 0 if self.sex == "male" else 1

    def height(self, landmark: str) -> float:
        """A landmark height or width from :data:`HEIGHTS` [m]."""
        return HEIGHTS[landmark] * self.stature

    def length(self, segment: str) -> float:
        """A joint-centre length from :data:`LIMBS` [m]."""
        return LIMBS[segment][self._column] * self.stature

    def segment_mass(self, segment: str) -> float:
        """A segment's mass from :data:`MASS_PERCENT` [kg]."""
        return MASS_PERCENT[segment][self._column] / 100.0 * self.mass

    def com_fraction(self, segment: str) -> float:
        """Where a segment's centre of mass lies along it, from its proximal end [0–1]."""
        return COM_PERCENT[segment][self._column] / 100.0

    def radius_for(self, segment: str, length: float) -> float:
        """The radius [m] of a cylinder of ``length`` [m] holding the segment's mass at
        :data:`TISSUE_DENSITY`: r = √(m / (ρ π L)).
        """
        from math import pi

        return sqrt(self.segment_mass(segment) / (TISSUE_DENSITY * pi * length))

    def to_json(self) -> dict[str, object]:
        return {
            "stature": self.stature,
            "mass": self.mass,
            "sex": self.sex,
            "percentile": self.percentile,
        }


def measures(
    stature: float | None = None,
    mass: float | None = None,
    sex: str = "male",
    percentile: float | None = None,
) -> Measures:
    """Validated :class:`Measures`.

    With ``percentile`` (0 < P < 100), stature and mass default to that percentile of the
    ANSUR II population of ``sex``, taken from its normal fit (mean and SD); given values
    override them. Without it, stature and mass default to the ANSUR II medians.

    Raises :class:`BodyError` naming the bad field: a stature outside 0.5–2.6 m, a mass outside
    10–400 kg, a percentile outside (0, 100), an unknown sex, a value that is not finite.
    """
    if sex not in SEXES:
        raise BodyError(f"sex: expected 'male' or 'female', got {sex!r}")
    mean_h, sd_h, mean_m, sd_m = ANSUR_II[sex]
    z = 0.0
    if percentile is not None:
        _check_finite("percentile", percentile)
        if not 0.0 < percentile < 100.0:
            raise BodyError(f"percentile: expected a value between 0 and 100, got {percentile:g}")
        z = NormalDist().inv_cdf(percentile / 100.0)
    derived = []
    if stature is None:
        stature = mean_h + z * sd_h
        derived.append("stature")
    if mass is None:
        mass = mean_m + z * sd_m
        derived.append("mass")
    _check_finite("stature", stature)
    _check_finite("mass", mass)
    for field, value, lo, hi, unit in (
        ("stature", stature, 0.5, 2.6, "metres"),
        ("mass", mass, 10.0, 400.0, "kilograms"),
    ):
        if lo <= value <= hi:
            continue
        if field in derived and percentile is not None:
            raise BodyError(
                f"percentile: {percentile:g} gives a {field} of {value:.3g} {unit}, "
                f"outside {lo:g}–{hi:g}; choose a percentile nearer the middle"
            )
        raise BodyError(f"{field}: expected {unit} between {lo:g} and {hi:g}, got {value:g}")
    return Measures(float(stature), float(mass), sex, percentile)


def _check_finite(field: str, value: float) -> None:
    if not isinstance(value, int | float) or not isfinite(value):
        raise BodyError(f"{field}: expected a finite number, got {value!r}")


class BodyError(PosplanError):
    """Bad input to the figure: a measure out of range, an unknown joint or control part."""
