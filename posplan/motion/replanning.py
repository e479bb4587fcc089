"""A new planning cycle when execution finds trouble (paper §3.1: when a motion "is in danger
of collision or is not fulfilled", execution invokes a new planning cycle, "temporarily
disabling the end effector's primary goal while the collision-avoiding goal is achieved";
§3.2: the fall-back to a joint-space path planner, Ching & Badler).

:func:`replan` starts from the current state (the last good frame, a look-ahead before the
trouble): the motion in trouble is stopped there, and

- **key postures**: a motion that ends in a key posture and falls behind its straight path,
  or meets the scene on it, runs again the way the planner's key postures go;
- **slower**: a motion that falls behind is given more time;
- **avoid**: a collision-avoiding goal is put in first, a via point for the part in danger
  clear of the scene part it would meet (searched along the scene's outward normal, up, and
  back along the way it came, the straight segments to and from it kept clear), while the
  part's primary goal is disabled; then the primary motion runs again from there;
- **joint-space**: when no via point clears, or the part has been rerouted twice already (a
  via point's own trouble counts against the motion it detours for, and the path then goes
  to that motion's goal), a path in joint space to a goal posture
  (:mod:`posplan.motion.joint_space_cycle`).

The motions that were to start later move later by the time the cycle adds. Each cycle is a
:class:`~posplan.motion.executed.Cycle`: when, why, what was replanned, how long it took.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from posplan.body import Pose
from posplan.motion.executed import Cycle
from posplan.motion.executor_state import ExecutorState
from posplan.motion.joint_space_cycle import delay as _delay
from posplan.motion.joint_space_cycle import joint_space
from posplan.motion.joint_space_cycle import stop as _stop
from posplan.motion.monitor import Trouble
from posplan.motion.schedule import Motion

#: How many times a motion that falls behind is given more time, and by how much.
SLOWER_TRIES, SLOWER = 2, 1.6
#: How many times one motion is rerouted by a via point before joint space is tried.
AVOID_TRIES = 2
#: The speed [m/s] a rerouted part moves at, and the shortest and longest leg [s].
AVOID_SPEED, SHORTEST, LONGEST = 0.5, 0.4, 1.5
#: How far [m] beyond the trouble a via point may lie, nearest first.
VIA_DISTANCES = (0.06, 0.1, 0.16, 0.24)
#: How far [m] the part's point keeps from the scene along a leg (about a hand's thickness).
LEG_CLEARANCE = 0.04
#: How soon [s] after the cycle's time a step must begin for the balance lost in the
#: look-ahead to be its trouble (the look-ahead's frames and one more).
STEP_AHEAD = 0.2


def replan(ex: ExecutorState, found: Trouble, t: float, trouble_pose: Pose) -> Cycle:
    """One planning cycle from time ``t`` [s] (the last good frame) for the trouble
    ``found`` in the frame ``trouble_pose`` (module docstring); changes ``ex.schedule``.
    """
    started = time.perf_counter()
    stepping = [m for m in ex.running(t + ex.dt) if m.primitive in ("step", "walk")]
    ahead = [] if stepping or found.kind != "balance" else _steps_ahead(ex, t)
    if ahead:  # the balance lost as a step's weight shift begins: the step's trouble
        from posplan.motion.walking_instead import walk_instead

        added, why = walk_instead(ex, ahead[0], t)
        seconds = time.perf_counter() - started
        reason = found.detail if added else f"{found.detail}; {why}"
        return Cycle(t, reason, found.part, "footsteps", added, seconds, bool(added))
    if stepping and found.kind not in ("collision", "blocked"):
        m = stepping[0]
        key = ("slower", m.planned if m.planned is not None else m.action)
        ex.attempts[key] = ex.attempts.get(key, 0) + 1
        if ex.attempts[key] <= SLOWER_TRIES:
            added = _slower(ex, m, t)
            seconds = time.perf_counter() - started
            return Cycle(t, found.detail, found.part, "slower", added, seconds, True)
    if stepping:
        from posplan.motion.walking_instead import walk_instead

        added, why = walk_instead(ex, stepping[0], t)
        seconds = time.perf_counter() - started
        reason = found.detail if added else f"{found.detail}; {why}"
        return Cycle(t, reason, found.part, "footsteps", added, seconds, bool(added))
    motion = _motion_to_replan(ex, found, t)
    if motion is not None and motion.primitive == "move" and ex.guide.guided(motion):
        key = ("key postures", motion.planned if motion.planned is not None else motion.action)
        ex.attempts[key] = ex.attempts.get(key, 0) + 1
        if ex.attempts[key] <= 1 and motion.index not in ex.keyed_paths:
            added = _key_postures_way(ex, motion, t)
            seconds = time.perf_counter() - started
            return Cycle(t, found.detail, found.part, "key-postures", added, seconds, True)
    if motion is not None and found.kind not in ("collision", "blocked"):
        key = ("slower", motion.planned if motion.planned is not None else motion.action)
        ex.attempts[key] = ex.attempts.get(key, 0) + 1
        if ex.attempts[key] <= SLOWER_TRIES:
            added = _slower(ex, motion, t)
            seconds = time.perf_counter() - started
            return Cycle(t, found.detail, found.part, "slower", added, seconds, True)
    if motion is None:
        why = f"no running motion moves the {found.part}, so none can be replanned"
        return Cycle(t, why, found.part, "avoid", (), time.perf_counter() - started, False)
    detoured = _detoured(ex, motion)  # a via point's trouble counts against its motion's
    owner = detoured or motion
    key = (found.part, owner.planned if owner.planned is not None else owner.action)
    ex.attempts[key] = ex.attempts.get(key, 0) + 1
    avoiding = found.kind in ("collision", "blocked")
    if avoiding and ex.attempts[key] <= AVOID_TRIES and motion.primitive == "move" and motion.point:
        added = _avoid(ex, found, motion, t, trouble_pose)
        if added:
            return Cycle(
                t, found.detail, found.part, "avoid", added, time.perf_counter() - started, True
            )
    if detoured is not None:  # the path goes where the via point was on the way to
        _stop(ex, motion, t)
    added, why = joint_space(ex, owner, t)
    return Cycle(
        t,
        found.detail if added else f"{found.detail}; {why}",
        found.part,
        "joint-space",
        added,
        time.perf_counter() - started,
        bool(added),
    )


def _steps_ahead(ex: ExecutorState, t: float) -> list[Motion]:
    """The steps and walks that begin within :data:`STEP_AHEAD` [s] after ``t``, the first
    first: the look-ahead's frames may be theirs.
    """
    ahead = [
        m
        for m in ex.schedule
        if m.primitive in ("step", "walk")
        and t - 1e-9 <= m.start <= t + STEP_AHEAD
        and m.end > m.start + 1e-9
    ]
    return sorted(ahead, key=lambda m: (m.start, m.index))


def _key_postures_way(ex: ExecutorState, m: Motion, t: float) -> tuple[str, ...]:
    """Run motion ``m`` again from ``t`` [s] the way the key postures go (from where the
    figure is to the key posture it ends in, :mod:`posplan.motion.guide`) instead of
    straight, over :data:`SLOWER` times the time it had left: the planner's own postures are
    balanced and clear of the scene, and the way between them mostly is.
    """
    rest = max(SLOWER * (m.end - t), SHORTEST)
    again = replace(m, index=len(ex.schedule), start=t, end=t + rest, origin="replanned")
    _stop(ex, m, t)
    _delay(ex, t, t + rest - m.end)
    ex.schedule.append(again)
    ex.keyed_paths.add(again.index)
    return (again.action,)


def _slower(ex: ExecutorState, m: Motion, t: float) -> tuple[str, ...]:
    """Run motion ``m`` again from ``t`` [s], from where its part is, over
    :data:`SLOWER` times the time it had left (at least :data:`SHORTEST`): a motion that
    falls behind its path, or loses the balance on it, is given the time to follow it.
    """
    rest = max(SLOWER * (m.end - t), SHORTEST)
    again = replace(m, index=len(ex.schedule), start=t, end=t + rest, origin="replanned")
    _stop(ex, m, t)
    _delay(ex, t, t + rest - m.end)
    ex.schedule.append(again)
    return (again.action,)


def _motion_to_replan(ex: ExecutorState, found: Trouble, t: float) -> Motion | None:
    """The motion in trouble: the one the monitor named, else the running ``move`` or
    ``orient`` whose part is on the same side as the part in danger (a head's: any).
    """
    if found.motion is not None and ex.schedule[found.motion].primitive in ("move", "orient"):
        return ex.schedule[found.motion]
    running = [m for m in ex.running(t + ex.dt) if m.primitive in ("move", "orient") and m.part]
    side = found.part.split("_")[0] if "_" in found.part else None
    same = [m for m in running if side and str(m.part).startswith(side)]
    moving = same or [m for m in running if m.part != "pelvis"] or running
    return max(moving, key=lambda m: m.end) if moving else None


def _detoured(ex: ExecutorState, m: Motion) -> Motion | None:
    """The motion that ``m``, a via point's move (:func:`_avoid`), detours for: the one put
    in right after the via point's first move (a via point's move run again keeps its
    action), followed on when that is a via point's too; None when ``m`` is no via point's.
    """
    for _ in range(len(ex.schedule)):
        if m.primitive != "move" or m.planned is not None or m.origin != "replanned":
            return None
        first = next(o for o in ex.schedule if o.action == m.action)
        if first.index + 1 >= len(ex.schedule):
            return None
        after = ex.schedule[first.index + 1]
        if after.primitive != "move" or after.start < first.end - 1e-6:
            return None
        if after.planned is not None:
            return after
        m = after  # a via point on the way to another via point: on to its motion
    return None


def _avoid(
    ex: ExecutorState, found: Trouble, m: Motion, t: float, trouble_pose: Pose
) -> tuple[str, ...]:
    """Put in a via point for the part in danger (module docstring); the actions added, or
    () when no via point clears.
    """
    pose = ex.poses[-1]
    part = found.part if found.part in ex.body.points else str(m.part)
    distance = ex.env.geometry.point_distance_field(cutoff=1.0)
    here = pose.point(part)
    x = trouble_pose.point(part)
    d, grad = distance(x.reshape(1, 3))
    normal = grad[0] / np.linalg.norm(grad[0]) if np.linalg.norm(grad[0]) > 1e-9 else None
    goal = np.asarray(m.point, dtype=float) if part == m.part else None
    via = _via_point(distance, here, x, normal, goal, max(0.0, -float(d[0])))
    if via is None:
        return ()
    agent = ex.env.agent
    pivot = m.pivot if part == m.part else None
    first = float(np.clip(np.linalg.norm(via - here) / AVOID_SPEED, SHORTEST, LONGEST))
    rest = float(
        np.clip(np.linalg.norm(np.asarray(m.point) - via) / AVOID_SPEED, SHORTEST, LONGEST)
    )
    rest = max(rest, m.end - t - first)
    shown = ", ".join(f"{v:.3f}" for v in via)
    avoid = Motion(
        len(ex.schedule),
        "move",
        f"move({agent}, {agent}.{pivot or 'toes'}, {agent}.{part}, [{shown}])",
        t,
        t + first,
        part,
        pivot,
        tuple(map(float, via)),
        origin="replanned",
    )
    resume = replace(
        m, index=avoid.index + 1, start=t + first, end=t + first + rest, origin="replanned"
    )
    _stop(ex, m, t)
    _delay(ex, t, t + first + rest - m.end)
    ex.schedule += [avoid, resume]
    return (avoid.action, resume.action)


def _via_point(distance, here, x, normal, goal, depth: float) -> np.ndarray | None:
    """The nearest via point (shortest way through it) whose legs keep the part's point
    :data:`LEG_CLEARANCE` from the scene, or None.
    """
    up = np.array([0.0, 0.0, 1.0])
    back = here - x
    directions = [normal, up, back, None if normal is None else normal + up]
    units = [
        u / np.linalg.norm(u) for u in directions if u is not None and np.linalg.norm(u) > 1e-9
    ]
    best, best_cost = None, np.inf
    for reach in VIA_DISTANCES:
        for u in units:
            via = x + (reach + depth) * u
            legs = [(here, via)] + ([(via, goal)] if goal is not None else [])
            if not all(_leg_clear(distance, a, b) for a, b in legs):
                continue
            cost = sum(float(np.linalg.norm(b - a)) for a, b in legs)
            if cost < best_cost:
                best, best_cost = via, cost
        if best is not None:
            return best
    return None


def _leg_clear(distance, a: np.ndarray, b: np.ndarray) -> bool:
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / 0.02)) + 1)
    points = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    d, _ = distance(points)
    # The goal end may touch what it grasps: only the way there must be clear.
    return bool(np.all(d[:-1] >= LEG_CLEARANCE) and d[-1] >= -1e-3)
