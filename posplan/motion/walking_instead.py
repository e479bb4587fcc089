"""Replanning a run of steps as footsteps the figure can take (paper §2.1: ``walk``, "a curved
sequence of foot steps"; §3.1: a motion that "is not fulfilled" invokes a new planning cycle).

The planner places each foot where the body is to stand, and a step it plans may be longer
than a person can take while the centre of mass stays over the stance foot (§3.3). When a step
is in trouble, the run of steps it belongs to (the steps, each starting as the one before
ends, with the pelvis's moves and turns among them) is replaced by a walk to where that run
leaves the feet: the pelvis's ground point midway between the feet, facing as they face, in
footsteps no longer than a stride (:func:`~posplan.motion.footsteps.plan_footsteps`).
"""

from __future__ import annotations

from dataclasses import replace
from math import atan2

import numpy as np

from posplan.motion.executor_state import ExecutorState
from posplan.motion.floor_route import floor_route
from posplan.motion.footsteps import foot_placement
from posplan.motion.schedule import Motion, delay_later
from posplan.motion.stepping import pelvis_ceiling

#: The time [s] one footstep of a replanned walk takes (weight shift, swing, settle).
FOOTSTEP_SECONDS = 1.0
#: Below this share of its standing height the pelvis rises before the first footstep (a
#: person stands up out of a squat before walking), over :data:`STAND_UP_SECONDS` [s].
CROUCHED, STAND_UP_SECONDS = 0.9, 0.8
#: How far [m] below the legs' reach a rise out of a crouch stops (the knees a little bent).
CEILING_ROOM = 0.02
#: How many times one walk is replanned round the scene, and the stride [m] its time is
#: counted in.
ROUND_TRIES, STRIDE = 2, 0.3
#: How close [s] a step's start must follow the previous one's end to belong to its run.
CHAINED = 0.25


def walk_instead(ex: ExecutorState, step: Motion, t: float) -> tuple[tuple[str, ...], str]:
    """Replace the run of steps of ``step`` from time ``t`` [s] by a walk (module docstring);
    the actions put in, or () and why not.
    """
    if step.primitive == "walk":
        return walk_round(ex, step, t)
    run = _run_of(ex.schedule, step)
    pose = ex.poses[-1]
    feet = {side: foot_placement(pose, side) for side in ("left", "right")}
    last: dict[str, tuple[float, float]] = {}
    for m in run:
        if m.primitive == "step" and m.side in feet and m.point is not None:
            last[str(m.side)] = (m.point[0], m.point[1])
    left = np.asarray(last.get("left", feet["left"].position))
    right = np.asarray(last.get("right", feet["right"].position))
    across = left - right
    heading = atan2(-across[0], across[1])  # the left foot to the left of the heading
    goal = 0.5 * (left + right)
    pelvis = pose.point("pelvis")
    end_of_run = max(m.end for m in run)
    # The pelvis as high as the run's own moves take it (standing up to walk), else held.
    heights = [m.point[2] for m in run if m.primitive == "move" and m.point is not None]
    height = float(max(heights, default=pelvis[2]))
    standing = ex.guide.standing_pelvis()
    height = min(height, standing)  # no higher than it stands upright
    added = _rise(ex, t)
    if added:
        height = float(added[0].point[2])  # type: ignore[index]
    begin = t + (STAND_UP_SECONDS if added else 0.0)
    facing = (float(np.cos(heading)), float(np.sin(heading)), 0.0)
    walks = route_walks(
        ex, pelvis[:2], (float(goal[0]), float(goal[1]), height), facing, begin, len(added)
    )
    if walks is None:
        return (), "the floor has no way to where the steps go"
    stretch = max(0.0, end_of_run - walks[-1].end)  # the walk takes the run's time at least
    walks[-1] = replace(walks[-1], end=walks[-1].end + stretch)
    for m in run:  # what the walk does instead: stopped where they were
        start = min(m.start, t)
        ex.schedule[m.index] = replace(m, start=start, end=max(start, min(m.end, t)))
        ex.tracks.pop(m.index, None)
        ex.steps.pop(m.index, None)
    delay_later(ex.schedule, end_of_run, walks[-1].end - end_of_run, keep=[m.index for m in run])
    ex.schedule += [*added, *walks]
    return tuple(m.action for m in (*added, *walks)), ""


def _rise(ex: ExecutorState, t: float) -> list[Motion]:
    """The rise out of a crouch before walking from ``t`` [s]: a move of the pelvis up to as
    high as the legs reach over the feet (no higher than it stands upright) over
    :data:`STAND_UP_SECONDS`, when the pelvis is below :data:`CROUCHED` of its standing
    height; else none.
    """
    pose = ex.poses[-1]
    standing = ex.guide.standing_pelvis()
    if pose.point("pelvis")[2] >= CROUCHED * standing:
        return []
    feet = [foot_placement(pose, side).position for side in ("left", "right")]
    mid = 0.5 * (np.asarray(feet[0]) + np.asarray(feet[1]))
    height = min(standing, pelvis_ceiling(pose, mid) - CEILING_ROOM)
    # Up to the standing height, the pelvis's ground point left to the balance (out of a
    # deep squat the ankles allow no straight way forward): a height goal.
    up = (float(mid[0]), float(mid[1]), height)
    ex.height_only.add(len(ex.schedule))
    shown = ", ".join(f"{v:.3f}" for v in up)
    agent = ex.env.agent
    return [
        Motion(
            len(ex.schedule),
            "move",
            f"move({agent}, {agent}.toes, {agent}.pelvis, [{shown}])",
            t,
            t + STAND_UP_SECONDS,
            "pelvis",
            "toes",
            up,
            origin="replanned",
        )
    ]


def _run_of(schedule: list[Motion], step: Motion) -> list[Motion]:
    """``step`` and the steps that follow it without a pause, with the moves of the pelvis
    and the turns of its forward axis that run among them.
    """
    run = [step]
    end = step.end
    for m in sorted(schedule, key=lambda m: m.start):
        if m.index == step.index or m.start < step.start - 1e-9:
            continue
        if m.primitive == "step" and m.start <= end + CHAINED:
            run.append(m)
            end = max(end, m.end)
    for m in schedule:
        if m in run or m.start > end - 1e-9 or m.end < step.start + 1e-9:
            continue
        if (m.primitive == "move" and m.part == "pelvis") or (
            m.primitive == "orient" and m.part == "forward_vector"
        ):
            run.append(m)
    return run


def walk_round(ex: ExecutorState, walk: Motion, t: float) -> tuple[tuple[str, ...], str]:
    """Replace ``walk`` from ``t`` [s] by walks along a way round the scene
    (:func:`~posplan.motion.floor_route.floor_route`), one walk to each of its corners, the
    last facing as the walk was to; the actions put in, or () and why not.
    """
    key = ("round", walk.planned if walk.planned is not None else walk.action)
    ex.attempts[key] = ex.attempts.get(key, 0) + 1
    if ex.attempts[key] > ROUND_TRIES or walk.point is None:
        return (), f"no way round for {walk.action} keeps the body clear of the scene"
    here = ex.poses[-1].point("pelvis")
    rise = _rise(ex, t)
    begin = t + (STAND_UP_SECONDS if rise else 0.0)
    walks = route_walks(ex, here[:2], walk.point, walk.direction, begin, len(rise), walk.planned)
    if walks is None:
        ex.height_only.discard(len(ex.schedule))
        return (), f"the floor has no way to where {walk.action} goes"
    end = walk.end
    ex.schedule[walk.index] = replace(
        walk, start=min(walk.start, t), end=max(min(walk.start, t), min(walk.end, t))
    )
    ex.steps.pop(walk.index, None)
    delay_later(ex.schedule, end, walks[-1].end - end, keep=[walk.index])
    ex.schedule += [*rise, *walks]
    return tuple(m.action for m in (*rise, *walks)), ""


def route_walks(
    ex: ExecutorState,
    start: np.ndarray,
    goal: tuple[float, float, float],
    facing: tuple[float, float, float] | None,
    begin: float,
    offset: int = 0,
    planned: int | None = None,
) -> list[Motion] | None:
    """Walks from ground point ``start`` to the pelvis goal ``goal`` [m] along the floor's way
    round the scene (:func:`~posplan.motion.floor_route.floor_route`), one to each corner,
    each facing the next corner and the last ``facing``, from ``begin`` [s]; numbered from
    the schedule's end plus ``offset``; None when the floor has no way.
    """
    corners = floor_route(ex.env, np.asarray(start)[:2], np.asarray(goal[:2]))
    if corners is None:
        return None
    agent = ex.env.agent
    out, before = [], np.asarray(start)[:2]
    for k, corner in enumerate(corners):
        ahead = corners[k + 1] if k + 1 < len(corners) else None
        d = np.subtract(ahead, corner) if ahead is not None else None
        toward = (float(d[0]), float(d[1]), 0.0) if d is not None else facing
        distance = float(np.linalg.norm(np.subtract(corner, before)))
        seconds = FOOTSTEP_SECONDS * (2.0 + np.ceil(distance / STRIDE))
        point = (float(corner[0]), float(corner[1]), float(goal[2]))
        out.append(
            Motion(
                len(ex.schedule) + offset + k,
                "walk",
                f"walk({agent}, [{point[0]:.3f}, {point[1]:.3f}, {point[2]:.3f}])",
                begin,
                begin + seconds,
                "pelvis",
                point=point,
                direction=toward,
                origin="replanned",
                planned=planned,
            )
        )
        begin, before = begin + seconds, np.asarray(corner)
    return out
