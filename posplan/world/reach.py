"""The figure's reach regions (paper Table 5: the horizontal reach, comfortable reach and frontal
orientation constraints), from its anthropometry and the chosen pivot joint.

Lengths are metres, z up. "When a hand is the end effector, the length of an arm is used as
the maximal horizontal reach"; the arm's length is the shoulder-to-grip distance of the figure
(0.355 H for the joint-centre links plus the grip point; ``reference/anthropometry.md`` §5
quotes 0.371 H). "When the end effector is the head, the maximal horizontal reach ... is the
length of the upper body from the pelvis to the head." Every region is measured on the figure
as it stands in the :class:`~posplan.body.Pose` given: the paper's "global placement of the
reachable region ... is a function of" the ground position, the forward vector, the pelvis
height and the torso vector.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import sqrt

import numpy as np

from posplan.body import Body, Pose
from posplan.body.anthropometry import ANSUR_II
from posplan.body.control import default_pivot
from posplan.errors import PosplanError

HANDS = ("right_hand", "left_hand")
#: Parts with a horizontal reach (Table 5 names the hands and the head).
REACHING_PARTS = (*HANDS, "head")
#: Pivots a hand may reach about: its shoulder, the torso's bend, the whole body on the toes.
HAND_PIVOTS = ("shoulder", "left_shoulder", "right_shoulder", "waist", "pelvis", "toes")
#: The comfortable band of the hand's distance from the shoulder, as fractions of the full
#: shoulder-to-grip reach: the elbow at 100° puts it at 0.64, at 60° at 0.87 (RULA's
#: comfortable elbow range; ``reference/anthropometry.md`` §5).
COMFORT_FRACTIONS = (0.64, 0.87)
#: How far a young adult standing with the feet fixed reaches beyond the outstretched arm
#: [m] (Duncan et al. 1990, functional reach), at the ANSUR II mean stature of each sex.
FUNCTIONAL_REACH = {"male": 0.42, "female": 0.37}
#: How far inside the reach ``approach_positions`` puts the goal [m], so that rounding
#: in a solver or a positioner keeps it inside.
REACH_MARGIN = 0.01
#: The angle between the approach directions ``approach_positions`` tries [deg].
APPROACH_STEP_DEG = 15.0
#: Slack of the closed comparisons: a point exactly on a region's boundary is inside [m].
TOLERANCE = 1e-9


class ReachError(PosplanError):
    """A reach asked of a part or about a pivot that has none."""


def neutral_point(body: Body, name: str) -> np.ndarray:
    """A control point's position in the neutral standing posture (facing +x, the pelvis
    over the origin) [m]: the figure's own frame, whatever posture it is in now.
    """
    cp = body.point(name)
    return body.neutral_positions[cp.joint] + np.asarray(cp.offset)


def side_of(hand: str) -> str:
    """``left`` or ``right``."""
    return hand.split("_", 1)[0]


def arm_length(body: Body, hand: str) -> float:
    """The shoulder-to-grip length of the arm of ``hand`` [m] (the arm hangs straight in
    the neutral posture, so it is the distance between the two points there).
    """
    _check_hand(hand)
    shoulder = neutral_point(body, f"{side_of(hand)}_shoulder")
    return float(np.linalg.norm(neutral_point(body, hand) - shoulder))


def horizontal_reach(
    body: Body, pose: Pose, hand: str, pivot: str | None = None
) -> tuple[np.ndarray, float]:
    """The maximal reach of ``hand`` (or the head) about ``pivot``: a centre (3,) [m] and a
    radius [m]; the horizontal reach constraint holds for a point whose ground distance from
    the centre is at most the radius.

    - ``shoulder`` (a hand's default pivot, Tables 1–2): centre the shoulder, radius the arm.
    - ``waist`` / ``pelvis``: the torso bends about the pivot and carries the shoulder on a
      sphere of radius |pivot → shoulder|; radius that plus the arm.
    - ``toes``: the whole body leans with the feet fixed; centre the shoulder, radius the arm
      plus the functional reach of :data:`FUNCTIONAL_REACH`, scaled by stature.
    - the head (pivot ``pelvis`` or none): centre the pelvis, radius |pelvis → head|.
    """
    if hand == "head":
        if pivot not in (None, "pelvis", "waist"):
            raise ReachError(f"the head reaches about the pelvis, not about {pivot!r}")
        radius = np.linalg.norm(neutral_point(body, "head") - neutral_point(body, "pelvis"))
        return pose.point("pelvis"), float(radius)
    _check_hand(hand)
    pivot = _hand_pivot(hand, pivot)
    shoulder_name = f"{side_of(hand)}_shoulder"
    arm = arm_length(body, hand)
    if pivot in ("waist", "pelvis"):
        torso = np.linalg.norm(neutral_point(body, shoulder_name) - neutral_point(body, pivot))
        return pose.point(pivot), float(torso + arm)
    if pivot == "toes":
        m = body.measures
        lean = FUNCTIONAL_REACH[m.sex] * m.stature / ANSUR_II[m.sex][0]
        return pose.point(shoulder_name), arm + lean
    return pose.point(shoulder_name), arm


#: How far above the shoulder's standing height the hand reaches on tiptoe, beyond the arm
#: [m] (the heels raised about this much).
TIPTOE = 0.08


def highest_reach(body: Body, hand: str) -> float:
    """The height [m] of the highest point ``hand`` reaches: the arm raised straight up
    from the standing shoulder, on tiptoe (:data:`TIPTOE`).
    """
    shoulder = neutral_point(body, f"{side_of(hand)}_shoulder")
    return float(shoulder[2] + arm_length(body, hand) + TIPTOE)


def vertical_shortfall(body: Body, hand: str, goal: np.ndarray) -> float:
    """How far [m] ``goal`` lies above the highest point ``hand`` reaches
    (:func:`highest_reach`; negative: that far below it).
    """
    return float(goal[2] - highest_reach(body, hand))


def ground_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The distance between the vertical projections of two points onto the floor [m]."""
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


def within_horizontal_reach(
    body: Body, pose: Pose, hand: str, point: np.ndarray, pivot: str | None = None
) -> bool:
    """Whether ``point`` [m] lies within the horizontal reach of ``hand`` about ``pivot``."""
    centre, radius = horizontal_reach(body, pose, hand, pivot)
    return ground_distance(centre, point) <= radius + TOLERANCE


@dataclass(frozen=True)
class ComfortRegion:
    """The comfortably reachable region of a hand: the shell ``inner ≤ |x − centre| ≤
    outer`` about the shoulder [m], cut by the frontal half-space (``front_origin``,
    horizontal unit ``front_normal``).
    """

    centre: np.ndarray
    inner: float
    outer: float
    front_origin: np.ndarray
    front_normal: np.ndarray

    def contains(self, point: np.ndarray) -> bool:
        d = float(np.linalg.norm(np.asarray(point) - self.centre))
        in_front = float(np.dot(np.asarray(point) - self.front_origin, self.front_normal))
        return self.inner - TOLERANCE <= d <= self.outer + TOLERANCE and in_front >= -TOLERANCE

    def horizontal_band(self, height: float) -> tuple[float, float] | None:
        """The ground distances from the shoulder at which the shell meets the height
        ``height`` [m]: (nearest, farthest), or None when the shell does not reach it.
        """
        dz = height - float(self.centre[2])
        if abs(dz) > self.outer + TOLERANCE:
            return None
        near = sqrt(max(self.inner**2 - dz**2, 0.0))
        return near, sqrt(max(self.outer**2 - dz**2, 0.0))


def comfortable_reach(body: Body, pose: Pose, hand: str) -> ComfortRegion:
    """The comfortably reachable region of ``hand`` as the figure stands (Table 5: "given as
    properties of the agent"): the elbow in its comfortable 60–100° band puts the grip
    between 0.64 and 0.87 of the arm's length from the shoulder, in front of the body.
    """
    arm = arm_length(body, hand)
    origin, normal = frontal_half_space(pose)
    lo, hi = COMFORT_FRACTIONS
    return ComfortRegion(
        pose.point(f"{side_of(hand)}_shoulder"), lo * arm, hi * arm, origin, normal
    )


def forward_axis(pose: Pose) -> np.ndarray:
    """The body's horizontal forward direction (3,), unit: the pelvis's forward vector
    projected onto the floor (its yaw when the pelvis is pitched straight down).
    """
    f = pose.vector("forward_vector").copy()
    f[2] = 0.0
    norm = np.linalg.norm(f)
    if norm < 1e-6:
        yaw = pose.q[pose.body.param_index["Hips.yaw"]]
        return np.array([np.cos(yaw), np.sin(yaw), 0.0])
    return f / norm


def frontal_half_space(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """The front half-space of Table 5, bounded by the frontal plane ("the vertical plane
    passing through the center of the body side to side"): its origin, the pelvis (3,) [m],
    and its horizontal unit normal, the forward axis.
    """
    return pose.point("pelvis"), forward_axis(pose)


def in_frontal_half_space(pose: Pose, point: np.ndarray) -> bool:
    """Whether ``point`` [m] lies in front of the frontal plane or on it."""
    origin, normal = frontal_half_space(pose)
    return float(np.dot(np.asarray(point) - origin, normal)) >= -TOLERANCE


def reach_ahead(body: Body, hand: str) -> float:
    """How far ahead of the pelvis, along the ground, the horizontal reach of ``hand``
    extends when the figure faces the point [m]: with the shoulder at ``(s_x, s_y)`` in the
    body's frame, ``s_x + √(r² − s_y²)``.
    """
    s = neutral_point(body, f"{side_of(hand)}_shoulder") - neutral_point(body, "pelvis")
    r = arm_length(body, hand)
    return float(s[0] + sqrt(max(r**2 - s[1] ** 2, 0.0)))


def walking_distance(body: Body, pose: Pose, point: np.ndarray) -> float:
    """The ground distance [m] the pelvis must still cover, the figure turning to face
    ``point``, before it is within the horizontal reach of a hand; 0 when it already is.
    """
    if any(within_horizontal_reach(body, pose, h, point) for h in HANDS):
        return 0.0
    ahead = max(reach_ahead(body, h) for h in HANDS)
    return max(ground_distance(pose.point("pelvis"), point) - ahead, 0.0)


def approach_positions(
    body: Body, pose: Pose, goal: np.ndarray, hand: str, comfortable: bool = False
) -> list[tuple[float, tuple[float, float], float]]:
    """Where the pelvis may stand, facing ``goal`` [m], to have it within the horizontal
    reach of ``hand`` (:data:`REACH_MARGIN` inside it) or, with ``comfortable``, in the middle
    of the comfortable band at the goal's height: one ground point per approach direction,
    every :data:`APPROACH_STEP_DEG` around the goal, the straight walk first. Each comes
    with its walking distance from where the pelvis is [m] and its facing [deg]; none when
    the comfortable shell, at the shoulder's height now, cannot meet the goal's height.
    """
    start = pose.point("pelvis")[:2]
    if hand == "head":
        s = np.zeros(2)
        d = horizontal_reach(body, pose, "head")[1] - REACH_MARGIN
    else:
        s = (neutral_point(body, f"{side_of(hand)}_shoulder") - neutral_point(body, "pelvis"))[:2]
        d = arm_length(body, hand) - REACH_MARGIN
        if comfortable:
            band = comfortable_reach(body, pose, hand).horizontal_band(float(goal[2]))
            if band is None:
                return []
            d = 0.5 * (band[0] + band[1])
    ahead = float(s[0] + sqrt(max(d**2 - s[1] ** 2, 0.0)))
    to_goal = goal[:2] - start
    base = (
        np.arctan2(to_goal[1], to_goal[0])
        if np.hypot(*to_goal) > 1e-9
        else np.arctan2(*forward_axis(pose)[1::-1])
    )
    out = []
    steps = int(round(180.0 / APPROACH_STEP_DEG))
    for k in range(2 * steps):
        offset = np.radians(APPROACH_STEP_DEG) * ((k + 1) // 2) * (1 if k % 2 else -1)
        angle = base + offset
        at = goal[:2] - ahead * np.array([np.cos(angle), np.sin(angle)])
        walk = float(np.linalg.norm(at - start))
        out.append((walk, (float(at[0]), float(at[1])), float(np.degrees(angle))))
    return out


def _check_hand(hand: str) -> None:
    if hand not in HANDS:
        known = ", ".join(REACHING_PARTS)
        raise ReachError(f"{hand!r} has no reach region; the parts that reach are {known}")


def _hand_pivot(hand: str, pivot: str | None) -> str:
    pivot = default_pivot(hand) if pivot is None else pivot
    if pivot not in HAND_PIVOTS:
        raise ReachError(f"a hand reaches about {', '.join(HAND_PIVOTS)}, not about {pivot!r}")
    if pivot.endswith("_shoulder"):
        if side_of(pivot) != side_of(hand):
            raise ReachError(f"the {hand} does not move about the {pivot}")
        pivot = "shoulder"
    return pivot
