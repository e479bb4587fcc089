"""Each primitive motion as a continuous goal over its interval (paper §3.1, the execution of
the chart; §2.1, Tables 1-2: a control point moved, or a control vector oriented, about a
pivot).

A :class:`Track` starts when its motion does, from where its part is then, and gives at each
time the goal the positioner is to meet in that frame:

- ``move``: the part's point a minimum-jerk share of the way to the goal *with respect to its
  pivot* (the part rides with the pivot while it moves, and the share of its offset from the
  pivot that is left shrinks to zero). A part moved about the toes (the whole figure) to where
  a key posture has it goes the way the key postures go instead (:mod:`posplan.motion.guide`);
- ``orient``: the vector turned that share of the way along the great circle;
- ``grasp``: the hand held where it is while the fingers close; ``lift``: the hand raised with
  the object; ``release``: the hand held while the fingers open.

Stepping and walking are :mod:`posplan.motion.stepping`'s.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from posplan.body import Body, Pose
from posplan.motion.approach import Approach
from posplan.motion.profiles import progress, slerp
from posplan.motion.schedule import Motion
from posplan.solvers.goals import Goal, PointGoal, VectorGoal
from posplan.world.arguments import PAIRED_PARTS

#: How high [m] ``lift`` raises the hand (and the object) at most: off its support, clear of
#: it; less when a part overhead is nearer (:func:`lift_height`).
LIFT_HEIGHT = 0.10
#: The share of each finger joint's flexion range a closed grip takes.
GRIP_SHARE = 0.6
#: Tolerance [m] of a track's point goal mid-way and at its end (the goal met to 1 mm).
MIDWAY_TOLERANCE, END_TOLERANCE = 2e-3, 1e-3
#: Tolerance [rad] of a track's vector goal (about 1 degree).
VECTOR_TOLERANCE = np.radians(1.0)


def pivot_point(pose: Pose, pivot: str | None) -> np.ndarray | None:
    """The world position [m] of a pivot: a control point, or the middle of a pair (``toes``,
    ``feet``); None when the figure has no point by that name.
    """
    if not pivot:
        return None
    names = PAIRED_PARTS.get(pivot, (pivot,))
    if not all(n in pose.body.points for n in names):
        return None
    return np.mean([pose.point(n) for n in names], axis=0)


@dataclass
class Track:
    """A motion being executed: what its part was when it started (``origin``: the point
    [m] or the unit vector, and the pivot's point ``pivot_origin`` [m]); a reach's final
    ``approach`` to its grasp (None: straight to the goal).
    """

    motion: Motion
    origin: np.ndarray
    pivot_origin: np.ndarray | None = None
    lift: float = 0.0
    path: Callable[[float], np.ndarray | None] | None = None
    height_only: bool = False
    given: tuple[float, np.ndarray] | None = None
    approach: Approach | None = None

    @property
    def is_vector(self) -> bool:
        return self.motion.primitive == "orient"

    def share(self, t: float) -> float:
        return progress(t, self.motion.start, self.motion.end)

    def target(self, t: float, pose: Pose) -> np.ndarray:
        """The track's point [m] (or unit vector) at time ``t`` [s], with ``pose`` the
        figure as it is (its pivot where it has moved to).
        """
        m, s = self.motion, self.share(t)
        if m.primitive == "orient":
            return slerp(self.origin, np.asarray(m.direction), s)
        if m.primitive == "lift":
            return self.origin + np.array([0.0, 0.0, self.lift * s])
        if m.primitive != "move" or m.point is None:  # grasp, release: held where it is
            return self.origin
        a = self.approach
        if a is not None and not self.height_only:
            # Where the way ends (the key postures' way may end short of the goal), and the
            # pre-grasp point off it.
            end = self._toward(m.end, pose)
            pregrasp = end + a.standoff * np.asarray(a.normal)
            split = a.split(m.start, m.end)
            if t >= split:  # the straight way in, from the pre-grasp point
                return pregrasp + progress(t, split, m.end) * (end - pregrasp)
            # The way to the goal run over [start, split], bent to end at the pre-grasp point.
            early = m.start + (t - m.start) * (m.end - m.start) / max(split - m.start, 1e-9)
            return self._toward(early, pose) + self.share(early) * (pregrasp - end)
        return self._toward(t, pose)

    def _toward(self, t: float, pose: Pose) -> np.ndarray:
        """A move's point [m] at ``t`` on its way to the goal (module docstring)."""
        m, s = self.motion, self.share(t)
        assert m.point is not None
        if self.path is not None:  # the key postures' way (a whole-figure move)
            on_path = self.path(min(t, m.end))
            if on_path is not None:
                return on_path
        goal = np.asarray(m.point, dtype=float)
        if self.height_only:  # the height is the goal; the ground point is drawn as far as it goes
            here = pose.point(str(m.part))
            xy = here[:2] + s * (goal[:2] - here[:2])
            return np.array([xy[0], xy[1], (1.0 - s) * self.origin[2] + s * goal[2]])
        start = self.origin
        here = pivot_point(pose, m.pivot) if self.pivot_origin is not None else None
        if here is not None:  # ride with the pivot: its offset from it shrinks to the goal's
            start = here + (self.origin - self.pivot_origin)
        return (1.0 - s) * start + s * goal

    def goal(self, t: float, pose: Pose) -> Goal:
        """The positioner's goal for this frame (paper §3.2: a point or vector goal)."""
        m = self.motion
        ending = t >= m.end - 1e-9
        value = tuple(float(v) for v in self.target(t, pose))
        self.given = (t, np.array(value))  # what this frame's solve is asked for
        if self.is_vector:
            return VectorGoal(
                str(m.part), value, pivot=m.pivot or "", tolerance=VECTOR_TOLERANCE, name=m.action
            )
        tol = END_TOLERANCE if ending else MIDWAY_TOLERANCE
        return PointGoal(str(m.part), value, pivot=m.pivot or "", tolerance=tol, name=m.action)

    def error(self, t: float, pose: Pose) -> float:
        """How far the part is from the track at ``t``: [m] for a point (its height for a
        height goal), [rad] for a vector.
        """
        # Against the goal the frame was given: the pivot has moved since (its ride counts
        # from the frame before), and a part that met its goal is not behind.
        asked = self.given is not None and abs(self.given[0] - t) < 1e-9
        target = self.given[1] if asked else self.target(t, pose)  # type: ignore[index]
        if self.height_only:
            return abs(float(pose.point(str(self.motion.part))[2] - target[2]))
        if self.is_vector:
            v = pose.vector(str(self.motion.part))
            return float(np.arccos(np.clip(v @ target, -1.0, 1.0)))
        return float(np.linalg.norm(pose.point(str(self.motion.part)) - target))


def start_track(
    motion: Motion, pose: Pose, lift: float = LIFT_HEIGHT, approach: Approach | None = None
) -> Track:
    """The track of ``motion`` from the figure ``pose`` at its start (``lift``: how high
    [m] a ``lift`` raises the hand; ``approach``: a reach's final approach to its grasp,
    :meth:`posplan.motion.holding.Holding.approach`).
    """
    part = str(motion.part)
    if motion.primitive == "orient":
        return Track(motion, pose.vector(part))
    origin, pivot = pose.point(part), pivot_point(pose, motion.pivot)
    return Track(motion, origin, pivot, lift=lift, approach=approach)


def finger_params(body: Body, side: str) -> list[int]:
    """The posture parameters that flex the fingers of one hand (``side`` left or right)."""
    prefix = f"{side.capitalize()}Hand"
    return [
        i
        for i, p in enumerate(body.params)
        if p.name.startswith(prefix) and p.name.split(".")[0] != prefix and "flexion" in p.name
    ]


def grip(body: Body, q: np.ndarray, side: str, closed: float) -> np.ndarray:
    """``q`` with the fingers of one hand ``closed`` of the way (0 as in the neutral posture,
    1 the grip: :data:`GRIP_SHARE` of the way from there to each finger joint's full flexion).
    """
    out = q.copy()
    neutral = body.neutral()
    for i in finger_params(body, side):
        rest = float(neutral[i])
        out[i] = rest + closed * GRIP_SHARE * (float(body.upper[i]) - rest)
    return out
