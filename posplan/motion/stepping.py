"""``step`` and ``walk`` executed (paper §2.1: a step lifts and places a foot; a walk is "a
curved sequence of foot steps"; §3.3: the centre of mass over the support polygon).

A step has three phases over its interval: the weight shifts onto the stance foot (both feet
stand while the support polygon the centre of mass is kept over shrinks smoothly from both
soles' to the stance sole's), the swing foot travels a low arc to its goal
(:func:`~posplan.motion.footsteps.swing`) while the stance foot alone stands, and the weight
settles back over both feet. The pelvis is carried over the stance foot through the step
(:func:`~posplan.motion.footsteps.pelvis_over`). A walk is the steps of
:func:`~posplan.motion.footsteps.plan_footsteps` from the feet to its goal, one after the other
over its interval.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from math import atan2, cos, sin

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from posplan.body import Body, Pose
from posplan.body.balance import convex_polygon, sole_corners
from posplan.motion.footsteps import (
    FootPlacement,
    Step,
    foot_placement,
    plan_footsteps,
    steps_of,
    swing,
)
from posplan.motion.frame_solve import Stance
from posplan.motion.profiles import minimum_jerk
from posplan.motion.schedule import Motion
from posplan.solvers.goals import Goal, PointGoal, VectorGoal

#: The share of a step's interval in which the weight shifts onto the stance foot, and the
#: share at which the swing foot lands (the rest is the weight settling).
SHIFT, LAND = 0.3, 0.85
#: The longest swing [m] of an executed walk's footsteps: a walk kept statically balanced
#: (the centre of mass over the stance sole at every frame, §3.3) takes short steps.
WALK_STRIDE = 0.35
#: The speed [m/s] the centre of mass shifts onto the stance foot at most, and the largest
#: share of a step the shift may take (the swing needs the rest).
SHIFT_SPEED, LONGEST_SHIFT = 0.5, 0.55
#: How far the pelvis moves toward the stance foot's sole at the height of the shift.
PELVIS_SHARE = 0.8
#: Weight of the pelvis's goal: it guides the weight shift; balance (a constraint) rules.
PELVIS_WEIGHT = 0.3
#: The share of a leg's length from hip to ankle it may span: the knee kept a little bent.
LEG_REACH = 0.96
#: How high [m] the swing foot rises at the middle of its arc.
FOOT_CLEARANCE = 0.05


def blend(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """The convex polygon (1 − s)·A ⊕ s·B (Minkowski), from A at s = 0 to B at s = 1; inside
    A's hull whenever B lies inside A, so the centre of mass kept over it never leaves A.
    """
    a = np.asarray(a, dtype=float)[:, :2]
    b = np.asarray(b, dtype=float)[:, :2]
    if s <= 0.0 or len(b) < 3:
        return a
    if s >= 1.0 or len(a) < 3:
        return b
    sums = ((1.0 - s) * a[:, None, :] + s * b[None, :, :]).reshape(-1, 2)
    try:
        hull = ConvexHull(sums)
    except (QhullError, ValueError):
        return b
    return sums[hull.vertices]


def _rotation(heading: float) -> np.ndarray:
    c, s = cos(heading), sin(heading)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class LegReach:
    """How high a figure's pelvis can stand over feet: each leg from hip to ankle at most
    :data:`LEG_REACH` of its ``length`` [m], the ankles ``ankle`` [m] over the floor and the
    pelvis point ``drop`` [m] over the hips (from the neutral posture).
    """

    length: float
    ankle: float
    drop: float

    @classmethod
    def of(cls, body: Body) -> LegReach:
        hip = body.neutral_positions[body.joint_index["LeftUpLeg"]]
        ankle = body.neutral_positions[body.joint_index["LeftFoot"]]
        pelvis = Pose(body, body.neutral(), hands=False).point("pelvis")
        return cls(float(np.linalg.norm(hip - ankle)), float(ankle[2]), float(pelvis[2] - hip[2]))

    def ceiling(self, feet: Sequence[np.ndarray], pelvis_xy: np.ndarray) -> float:
        """The highest the pelvis [m] can be over ``pelvis_xy`` with the feet at ``feet``
        (ground points (x, y) [m]).
        """
        reach = LEG_REACH * self.length
        lowest = np.inf
        for foot in feet:
            span = float(np.linalg.norm(np.asarray(foot)[:2] - np.asarray(pelvis_xy)[:2]))
            lowest = min(lowest, self.ankle + np.sqrt(max(reach * reach - span * span, 0.0)))
        return float(lowest + self.drop)


@dataclass
class StepTrack:
    """A step being executed (module docstring): its ``step`` (swing start and end, and the
    stance), the sole points' offsets from the foot point in the foot's own frame, the
    polygons, and the pelvis's start [m].
    """

    motion: Motion
    start: float
    end: float
    step: Step
    heel: np.ndarray
    toes: np.ndarray
    both: np.ndarray
    stance_polygon: np.ndarray
    pelvis: np.ndarray
    legs: LegReach
    height: float | None = None
    shift: float = SHIFT
    landed: np.ndarray | None = None

    @property
    def side(self) -> str:
        return self.step.end.side

    @property
    def stance_side(self) -> str:
        return self.step.stance.side

    def tau(self, t: float) -> float:
        return min(1.0, max(0.0, (t - self.start) / max(self.end - self.start, 1e-9)))

    def weight_share(self, t: float) -> float:
        """How much of the weight has shifted onto the stance foot at ``t`` (0 to 1)."""
        tau = self.tau(t)
        if tau < self.shift:
            return minimum_jerk(tau / self.shift)
        if tau <= LAND:
            return 1.0
        return 1.0 - minimum_jerk((tau - LAND) / (1.0 - LAND))

    def landing(self, t: float) -> bool:
        """Whether ``t`` is the swing's last frame or past it (the foot due on the floor)."""
        return self.tau(t) >= LAND - 1e-9

    def stance(self, t: float, pose: Pose) -> Stance:
        """The feet that stand at ``t`` and the polygon the centre of mass keeps over."""
        tau = self.tau(t)
        if tau < self.shift:
            poly = blend(self.both, self.stance_polygon, minimum_jerk(tau / self.shift))
            return Stance(polygon=_corners(poly))
        if tau <= LAND:
            return Stance((self.stance_side,), _corners(self.stance_polygon))
        if self.landed is None:
            self.landed = soles(pose)
        poly = blend(self.stance_polygon, self.landed, minimum_jerk((tau - LAND) / (1.0 - LAND)))
        return Stance(polygon=_corners(poly))

    def goals(self, t: float, pelvis_base: np.ndarray | None) -> list[Goal]:
        """The swing foot's heel and toes on their arc (while it swings), and the pelvis
        carried over the stance foot from ``pelvis_base`` (the pelvis's own track, when
        another motion moves it; else where the step takes it).
        """
        tau = self.tau(t)
        out: list[Goal] = []
        if self.shift <= tau <= LAND:
            s = minimum_jerk((tau - self.shift) / (LAND - self.shift))
            foot, heading = swing(self.step.start, self.step.end, s, clearance=FOOT_CLEARANCE)
            turn = _rotation(heading)
            other = f"{self.stance_side}_toes"
            for name, offset in (("heel", self.heel), ("toes", self.toes)):
                target = tuple(float(v) for v in foot + turn @ offset)
                point = f"{self.side}_{name}"
                out.append(PointGoal(point, target, pivot=other, name=f"{point} stepping"))
            sole = f"{self.side}_sole_vector"  # level, so that no corner of it meets the floor
            out.append(VectorGoal(sole, (0.0, 0.0, 1.0), pivot=other, name=f"{sole} stepping"))
        base = self.pelvis_base(t) if pelvis_base is None else np.asarray(pelvis_base)
        # Drawn toward the stance sole's middle as the weight shifts, from wherever it is.
        share = PELVIS_SHARE * self.weight_share(t)
        xy = base[:2] + share * (np.mean(self.stance_polygon, axis=0) - base[:2])
        z = min(float(base[2]), self.highest_pelvis(t, xy))
        target = (float(xy[0]), float(xy[1]), z)
        out.append(PointGoal("pelvis", target, weight=PELVIS_WEIGHT, tolerance=1.0, name="pelvis"))
        return out

    def highest_pelvis(self, t: float, pelvis_xy: np.ndarray) -> float:
        """The highest the pelvis [m] can be over ``pelvis_xy`` with both feet where they are
        at ``t`` (the swing foot on its arc) and each leg at most :data:`LEG_REACH` of its
        length from hip to ankle: the pelvis lowers for a long step.
        """
        tau = self.tau(t)
        s = minimum_jerk(min(1.0, max(0.0, (tau - self.shift) / (LAND - self.shift))))
        swing_at, _ = swing(self.step.start, self.step.end, s, clearance=FOOT_CLEARANCE)
        return self.legs.ceiling([np.asarray(self.step.stance.position), swing_at[:2]], pelvis_xy)

    def pelvis_base(self, t: float) -> np.ndarray:
        """Where the pelvis goes with the step alone: its start moved by half the swing
        foot's travel, as the feet's midpoint moves, height held.
        """
        s = minimum_jerk(self.tau(t))
        travel = np.subtract(self.step.end.position, self.step.start.position)
        rise = 0.0 if self.height is None else self.height - self.pelvis[2]
        return self.pelvis + np.array([0.5 * s * travel[0], 0.5 * s * travel[1], s * rise])


def _shift_share(pose: Pose, sole: np.ndarray, duration: float) -> float:
    """The share of a step's ``duration`` [s] its weight shift takes: long enough for the
    centre of mass to reach the stance sole's middle at :data:`SHIFT_SPEED`, at least
    :data:`SHIFT` and at most :data:`LONGEST_SHIFT` of the step.
    """
    way = float(np.linalg.norm(pose.com()[:2] - np.mean(sole, axis=0)))
    share = way / SHIFT_SPEED / max(duration, 1e-9)
    return float(np.clip(share, SHIFT, LONGEST_SHIFT))


def pelvis_ceiling(pose: Pose, pelvis_xy: np.ndarray) -> float:
    """The highest the pelvis [m] can stand over ``pelvis_xy`` with both feet where ``pose``
    has them (:class:`LegReach`).
    """
    feet = [pose.point(f"{side}_foot") for side in ("left", "right")]
    return LegReach.of(pose.body).ceiling(feet, pelvis_xy)


def soles(pose: Pose, sides: tuple[str, ...] = ("left", "right")) -> np.ndarray:
    """The support polygon (k, 2) [m] of the standing feet ``sides``: the convex hull of
    their soles' corners, whatever their height (they stand by the plan, to the millimetre;
    a contact test would drop a sole landed a few millimetres tilted).
    """
    return convex_polygon(np.vstack([sole_corners(pose, s)[:, :2] for s in sides]))


def _corners(polygon: np.ndarray) -> tuple[tuple[float, float], ...]:
    return tuple((float(x), float(y)) for x, y in np.asarray(polygon)[:, :2])


def start_step(
    motion: Motion,
    pose: Pose,
    start: float,
    end: float,
    goal: FootPlacement,
    height: float | None = None,
) -> StepTrack:
    """The track of one step of foot ``goal.side`` to ``goal`` over [``start``, ``end``]
    [s], from the figure ``pose`` at its start; the pelvis rises (or lowers) to ``height``
    [m] over the step when given, else keeps its height.
    """
    side = goal.side
    other = "right" if side == "left" else "left"
    now = foot_placement(pose, side)
    stance = foot_placement(pose, other)
    foot = pose.point(f"{side}_foot")
    back = _rotation(-now.heading)
    heel = back @ (pose.point(f"{side}_heel") - foot)
    toes = back @ (pose.point(f"{side}_toes") - foot)
    stance_sole = convex_polygon(sole_corners(pose, other)[:, :2])
    return StepTrack(
        motion,
        start,
        end,
        Step(now, goal, stance),
        heel,
        toes,
        soles(pose),
        stance_sole,
        pose.point("pelvis"),
        legs=LegReach.of(pose.body),
        height=height,
        shift=_shift_share(pose, stance_sole, end - start),
    )


@dataclass
class WalkTrack:
    """A walk being executed: its footsteps, one :class:`StepTrack` at a time over equal
    shares of the walk's interval.
    """

    motion: Motion
    placements: list[FootPlacement]
    current: StepTrack | None = None
    taken: int = 0
    steps: list[Step] = field(default_factory=list)

    def track_at(self, t: float, pose: Pose) -> StepTrack | None:
        """The step running at ``t`` (started from ``pose`` when it is new), or None: the
        walk's interval shared equally among its steps.
        """
        n = len(self.placements)
        if n == 0:
            return None
        d = (self.motion.end - self.motion.start) / n
        k = min(max(int((t - self.motion.start) / d - 1e-9), 0), n - 1)
        if self.current is None or self.taken != k:
            a = self.motion.start + k * d
            height = self.motion.point[2] if self.motion.point is not None else None
            self.current = start_step(self.motion, pose, a, a + d, self.placements[k], height)
            self.taken = k
        return self.current


def start_walk(motion: Motion, pose: Pose, heading: float | None) -> WalkTrack:
    """The walk of ``motion`` to its pelvis goal from the figure ``pose`` at its start,
    ending at ``heading`` [rad] (None: the direction of travel).
    """
    goal = motion.point if motion.point is not None else tuple(pose.point("pelvis"))
    left, right = foot_placement(pose, "left"), foot_placement(pose, "right")
    placements = plan_footsteps(
        left, right, (float(goal[0]), float(goal[1])), heading, stride=WALK_STRIDE
    )
    return WalkTrack(motion, list(placements), steps=steps_of(left, right, list(placements)))


def heading_of(direction: tuple[float, float, float] | None) -> float | None:
    """The heading [rad] of a direction's ground projection, None when it has none."""
    if direction is None or abs(direction[0]) + abs(direction[1]) < 1e-9:
        return None
    return atan2(direction[1], direction[0])


def facing_after(schedule: Sequence[Motion], m: Motion) -> float | None:
    """The body's heading [rad] that a turn of the pelvis running with ``m`` (or starting
    as it ends) gives, or None when no such turn runs.
    """
    for other in schedule:
        if other.primitive != "orient" or other.part != "forward_vector":
            continue
        if other.start < m.end + 0.05 and other.end > m.start - 1e-9:
            return heading_of(other.direction)
    return None


def landing_heading(schedule: Sequence[Motion], m: Motion, before: Pose) -> float:
    """The heading [rad] step ``m``'s foot lands with: :func:`facing_after`, else the
    foot's own in the figure ``before``.
    """
    facing = facing_after(schedule, m)
    return facing if facing is not None else foot_placement(before, str(m.side)).heading
