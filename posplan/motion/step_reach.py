"""Which planned steps are too long to take with the weight over the other foot (paper §2.1:
``step`` places one foot, ``walk`` is "a curved sequence of foot steps"; §3.1, execution).

Execution takes a step statically: the centre of mass moves over the stance foot, then the
swing foot travels and lands. The swing leg must then reach from a hip above the stance foot
to the landing point, so the landing can be no farther from the stance foot than a share of
the leg's length, the stance knee bent to lower the hip (:data:`STEP_REACH`). The planner's
steps know nothing of this: a step toward an object 55 cm away is one step in the chart. A
step longer than that is better walked from the start, in strides the legs can take, than
found out mid-swing with the foot short of the floor.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from posplan.body import Pose
from posplan.motion.executed import Cycle
from posplan.motion.executor_state import ExecutorState
from posplan.motion.footsteps import foot_placement
from posplan.motion.schedule import Motion
from posplan.motion.stepping import LegReach

#: The longest span [share of the leg's length, hip to ankle] from the stance foot to the
#: landing point of a step taken with the weight over the stance foot: with the hip lowered
#: to 80 % of the leg's reach, the swing leg (96 % of its length) spans √(0.96² − 0.8²) ≈ 0.53.
STEP_REACH = 0.53


@dataclass(frozen=True)
class LongStep:
    """A step motion whose landing is ``span`` [m] from the stance foot, over ``limit`` [m]."""

    motion: Motion
    span: float
    limit: float

    @property
    def reason(self) -> str:
        side = self.motion.side or "a"
        return (
            f"the {side} foot's step lands {self.span * 100.0:.0f} cm from the other foot, "
            f"more than the {self.limit * 100.0:.0f} cm a leg spans with the weight over it"
        )


def long_steps(
    schedule: Sequence[Motion], pose: Pose, since: float, until: float
) -> list[LongStep]:
    """The steps of ``schedule`` starting from ``since`` and before ``until`` [s] that land
    farther from the stance foot than :data:`STEP_REACH` of the leg's length, the feet
    first where ``pose`` (the figure at ``since``) has them and then where the earlier of
    those steps put them.
    """
    limit = STEP_REACH * LegReach.of(pose.body).length
    feet = {side: np.asarray(foot_placement(pose, side).position) for side in ("left", "right")}
    out: list[LongStep] = []
    steps = sorted(
        (m for m in schedule if m.primitive == "step" and m.point is not None and m.side),
        key=lambda m: m.start,
    )
    for m in steps:
        if m.start < since - 1e-9:
            continue
        if m.start >= until - 1e-9:
            break
        side = str(m.side)
        other = "right" if side == "left" else "left"
        landing = np.asarray(m.point[:2], dtype=float)  # type: ignore[index]
        span = float(np.linalg.norm(landing - feet[other]))
        if span > limit:
            out.append(LongStep(m, span, limit))
        feet[side] = landing
    return out


def walk_long_steps(ex: ExecutorState, since: float, t: float) -> None:
    """A planning cycle at ``since`` [s], the last frame, when a step starting before the
    frame at ``t`` is longer than the legs take statically (:func:`long_steps`): the run
    of steps is walked instead (:func:`~posplan.motion.walking_instead.walk_instead`), and
    the cycle recorded in ``ex.cycles``. A step is judged once.
    """
    from posplan.motion.walking_instead import walk_instead

    started = time.perf_counter()
    found = [
        s
        for s in long_steps(ex.schedule, ex.poses[-1], since, t)
        if s.motion.index not in ex.walked
    ]
    if not found:
        return
    first = found[0]
    ex.walked.add(first.motion.index)
    added, why = walk_instead(ex, first.motion, since)
    reason = first.reason if added else f"{first.reason}; {why}"
    seconds = time.perf_counter() - started
    part = f"{first.motion.side}_foot"
    ex.cycles.append(Cycle(since, reason, part, "footsteps", added, seconds, bool(added)))
