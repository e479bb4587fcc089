"""The key postures as a guide for execution (paper §3.1-3.2: the planner's positioner has
already found a posture for each placement; execution moves between them).

A key posture belongs to the planned motions that end in it: the first motion of the whole
figure (moved about the toes) that the key posture puts at its goal, and the motions that end
when the key posture is shown. While that motion runs, the reference posture goes from the
posture the figure had when the motion started to the key posture, a minimum-jerk share of the
way; outside those intervals there is no reference.

Each frame's positioner then starts from the previous frame's posture moved on by the
reference's change over the frame (the pelvis and the legs left out: the feet must stay
exactly where they stand), the reference's pelvis is a soft goal, and a whole-figure motion
that ends in a key posture follows the reference's way for its part. The solve corrects the
seed as little as it can to meet the frame's goals and constraints, so the figure moves as the
planned postures do (a bend stays a bend, a squat a squat), while the goals and constraints
rule. When replanning runs the motion again, the reference starts again from where the
figure is. With no key posture ahead, the upper body's seed relaxes toward the neutral posture
instead, so that what no goal needs does not stay bent.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from posplan.body import Body, Pose
from posplan.motion.profiles import progress
from posplan.motion.schedule import Motion

#: How close [m] a key posture puts a motion's part to its goal to count as where it ends
#: (the planner's postures meet the viewing goals within their tolerances, not exactly), and
#: how long [s] before the key posture's time that motion may end.
KEY_REACH, KEY_WINDOW = 0.1, 2.0
#: The share of the way to its rest (the neutral posture) the upper body's seed goes each
#: frame while no key posture guides it: what no goal needs relaxes (the pelvis and the trunk
#: come upright, an arm hangs), in about 0.4 s at 30 frames a second.
RELAX = 0.03
#: The posture parameters the guide's seed leaves to the goals and the standing constraints.
_ROOT = ("Hips.x", "Hips.y", "Hips.z", "Hips.yaw", "Hips.pitch", "Hips.roll")
_LEGS = (
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "LeftToeBase",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
    "RightToeBase",
)


#: How near [m] the feet must stand to the key posture's for its part to be a move's goal.
KEY_FEET = 0.02
#: How far [m] off a move's stated goal its key posture's part may be to be its goal; for a
#: move of the whole figure (about the toes: the pelvis lowered, the eyes lowered to look) the
#: stated goal is a height over the feet, and balance puts the point where it is.
KEY_GOAL, KEY_GOAL_POSTURAL = 0.15, 0.4


class Guide:
    """Key postures ``keys`` ((time [s], posture q)) of the figure ``body`` over the chart
    ``schedule`` (module docstring).
    """

    def __init__(
        self, body: Body, keys: Sequence[tuple[float, np.ndarray]], schedule: Sequence[Motion]
    ) -> None:
        self.body = body
        #: The key posture of each planned motion that ends in one, by its planned index.
        self.keys: dict[int, np.ndarray] = {}
        for time_, q in sorted(keys, key=lambda k: k[0]):
            taken = frozenset(self.keys)
            owner = _first_met(body, np.asarray(q, dtype=float), time_, schedule, taken)
            if owner is not None and schedule[owner].planned is not None:
                self.keys.setdefault(int(schedule[owner].planned), np.asarray(q, dtype=float))
            for m in schedule:  # every motion that ends when the key posture is shown
                if m.planned is not None and abs(m.end - time_) < 1e-6:
                    self.keys.setdefault(int(m.planned), np.asarray(q, dtype=float))
        self._from: dict[int, np.ndarray] = {}  # the posture each guided motion started from
        self.rest = body.neutral()
        names = [p.name for p in body.params]
        self.lower_body = np.array([n in _ROOT or n.split(".")[0] in _LEGS for n in names])
        # What relaxes: the upper body and the pelvis's tilt (it comes upright over the legs).
        self.relaxing = ~self.lower_body | np.isin(names, ("Hips.pitch", "Hips.roll"))

    def guided(self, m: Motion) -> bool:
        """Whether a key posture is where motion ``m`` ends."""
        return m.planned is not None and m.planned in self.keys

    def key_goal(self, m: Motion, pose: Pose) -> tuple[float, float, float] | None:
        """Where the key posture that ``m`` ends in puts ``m``'s part [m], when that is the
        better goal for a move: the feet of the figure ``pose`` stand where the key
        posture's do (within :data:`KEY_FEET`) and the point is off ``m``'s goal but within
        :data:`KEY_GOAL` of it (:data:`KEY_GOAL_POSTURAL` about the toes). The planner met
        a region, a reach or a tolerance there, and the key posture is its answer, balanced
        and clear; else None.
        """
        if not self.guided(m) or m.primitive != "move" or m.point is None or m.part is None:
            return None
        key = Pose(self.body, self.keys[int(m.planned)], hands=False)  # type: ignore[arg-type]
        for side in ("left", "right"):
            if np.linalg.norm(key.point(f"{side}_foot") - pose.point(f"{side}_foot")) > KEY_FEET:
                return None
        there = key.point(str(m.part))
        off = float(np.linalg.norm(there - np.asarray(m.point, dtype=float)))
        limit = KEY_GOAL_POSTURAL if m.pivot in ("toes", "feet") else KEY_GOAL
        if not 1e-3 < off <= limit:
            return None
        return (float(there[0]), float(there[1]), float(there[2]))

    def begin(self, m: Motion, q: np.ndarray) -> None:
        """Motion ``m`` starts with the figure in posture ``q``."""
        if self.guided(m):
            self._from[m.index] = np.array(q, dtype=float)

    def forget(self, index: int) -> None:
        self._from.pop(index, None)

    def reference(self, t: float, running: Sequence[Motion]) -> np.ndarray | None:
        """The reference posture at ``t`` [s] of the guided motion running then (the latest
        started), or None.
        """
        owners = [m for m in running if m.index in self._from]
        if not owners:
            return None
        m = max(owners, key=lambda m: (m.start, m.index))
        s = progress(t, m.start, m.end)
        start = self._from[m.index]
        return start + s * (self.keys[int(m.planned)] - start)  # type: ignore[arg-type]

    def point(self, name: str, t: float, running: Sequence[Motion]) -> np.ndarray | None:
        """The reference posture's control point ``name`` [m] at ``t``, or None."""
        q = self.reference(t, running)
        return None if q is None else Pose(self.body, q, hands=False).point(name)

    def seed(self, q: np.ndarray, t: float, dt: float, running: Sequence[Motion]) -> np.ndarray:
        """The previous frame's posture ``q`` moved on by the reference's change from
        ``t - dt`` to ``t``, the pelvis and the legs left as they are.
        """
        now, before = self.reference(t, running), self.reference(t - dt, running)
        if now is None or before is None:  # no key posture ahead: the upper body relaxes
            return q + np.where(self.relaxing, RELAX * (self.rest - q), 0.0)
        return q + np.where(self.lower_body, 0.0, now - before)

    def standing_pelvis(self) -> float:
        """The height [m] of the pelvis of the figure standing upright (its neutral posture)."""
        return float(Pose(self.body, self.body.neutral(), hands=False).point("pelvis")[2])


def _first_met(
    body: Body,
    q: np.ndarray,
    time_: float,
    schedule: Sequence[Motion],
    taken: frozenset[int] = frozenset(),
) -> int | None:
    """The motion (its index in ``schedule``) that a key posture ``q`` at ``time_`` [s] ends:
    the first, by end, of the whole-figure moves ending by ``time_`` (within
    :data:`KEY_WINDOW`) whose goal ``q`` meets (the point within :data:`KEY_REACH`); else
    the longest one ending at ``time_``; else None. Motions in ``taken`` (by planned index)
    already end in a key posture.
    """
    pose = Pose(body, q, hands=False)
    ending = [
        m
        for m in schedule
        if m.end <= time_ + 1e-6 and m.planned is not None and m.planned not in taken
    ]
    for m in sorted(ending, key=lambda m: (m.end, m.index)):
        if m.primitive != "move" or m.point is None or m.part not in body.points:
            continue
        if m.pivot not in ("toes", "feet") or m.end < time_ - KEY_WINDOW:
            continue
        if np.linalg.norm(pose.point(str(m.part)) - np.asarray(m.point)) <= KEY_REACH:
            return m.index
    at = [m for m in ending if abs(m.end - time_) < 1e-6]
    return max(at, key=lambda m: m.duration).index if at else None
