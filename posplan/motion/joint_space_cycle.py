"""The joint-space replanning cycle (paper §3.2: "dropping down to the joint space formulation
occurs only when further planning using the task space measurements is no longer feasible";
the path planner of Ching & Badler; §3.3: balance).

:func:`joint_space` replaces the motion in trouble from time ``t`` by a path in joint space:

- **the whole figure**, first: a goal posture where the feet stand now (the key posture the
  motion ends in, moved onto the feet, or the motion's goal solved there as a frame is,
  :mod:`posplan.motion.path_goal`), and a path to it over the legs, the pelvis, the spine,
  the neck and both arms with the standing feet planted
  (:func:`~posplan.motion.whole_body_path.plan_whole_body_path`); the next goal posture is
  tried when one cannot be reached, within :data:`WHOLE_SECONDS`;
- **the motion's chain**, when the whole figure finds no path: the goal posture is solved
  clear of the scene and balanced, and a path to it searched over the chain from the
  motion's pivot (:func:`~posplan.motion.joint_path.plan_joint_path`).

One motion gets at most :data:`TRIES` joint-space cycles: a path that brought the figure to
its goal and met the same trouble after it would only be planned again.
The other motions running then stop and run again after the path, from where it leaves them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from posplan.body import Pose
from posplan.body.balance import margin, support_polygon
from posplan.body.joint_speeds import peak_speeds
from posplan.motion.executor_state import ExecutorState
from posplan.motion.holding import PALM_DEPTH
from posplan.motion.joint_path import JointPathError, plan_joint_path, posture_checker
from posplan.motion.monitor import DANGER
from posplan.motion.path_goal import goal_postures
from posplan.motion.profiles import minimum_jerk
from posplan.motion.schedule import Motion, delay_later
from posplan.motion.stepping import soles
from posplan.motion.whole_body_path import WholeBodyPath, plan_whole_body_path
from posplan.solvers.goals import (
    Balance,
    BodyClearance,
    FeetFixed,
    JointLimits,
    PointGoal,
    VectorGoal,
)
from posplan.solvers.problem import ProblemError, placement_problem
from posplan.solvers.scipy_ik import ScipyIK

#: How many joint-space cycles one motion gets.
TRIES = 2
#: The speed [rad/s] of a chain path's fastest joint, and the shortest path [s].
JOINT_SPEED, SHORTEST_PATH = 1.0, 0.5
#: The wall time [s] a path search may take, and the whole figure's goals and paths together.
SEARCH_SECONDS, WHOLE_SECONDS = 8.0, 14.0
#: The chain's goal posture solve's restarts (each a whole descent with the clearance).
CHAIN_RESTARTS = 2
#: The shortest time [s] a motion stopped for the path runs again after it.
SHORTEST = 0.4

Path = Callable[[float], tuple[list[int], np.ndarray]]


def joint_space(ex: ExecutorState, m: Motion, t: float) -> tuple[tuple[str, ...], str]:
    """A joint-space path for motion ``m`` from ``t`` [s] (module docstring): the actions
    put in, or () and why not.
    """
    key = ("joint-space", m.planned if m.planned is not None else m.action)
    ex.attempts[key] = ex.attempts.get(key, 0) + 1
    if ex.attempts[key] > TRIES:
        return (), f"joint space was tried {TRIES} times for {m.action} already"
    why_whole = ""
    if m.primitive in ("move", "orient") and m.part is not None:
        found = _whole_figure(ex, m, t)
        if isinstance(found, str):
            why_whole = found
        else:
            return schedule_path(ex, m, t, *found), ""
    found = _chain(ex, m, t)
    if isinstance(found, str):
        return (), f"{why_whole}; {found}" if why_whole else found
    return schedule_path(ex, m, t, *found), ""


def _whole_figure(ex: ExecutorState, m: Motion, t: float) -> tuple[float, Path] | str:
    """The whole figure's path to a goal posture of ``m`` where the feet stand (the key
    posture ``m`` ends in, moved there, or solved there: :mod:`posplan.motion.path_goal`):
    its duration [s] and its postures by time, or why there is none. Each goal gets what is
    left of :data:`WHOLE_SECONDS`.
    """
    pose = ex.poses[-1]
    body = ex.body
    field = ex.holding.field(ex.schedule, t)
    key = ex.guide.keys.get(int(m.planned)) if m.planned is not None else None
    began = time.perf_counter()
    why: list[str] = []
    for goal in goal_postures(body, pose, key, m, field, why):
        left = WHOLE_SECONDS - (time.perf_counter() - began)
        if left <= 0.0:
            why.append(f"no time was left of the {WHOLE_SECONDS:.0f} s for another goal")
            break
        try:
            path = plan_whole_body_path(
                body,
                pose.q,
                goal,
                field,
                soles(pose),
                peak_speeds(body),
                seed=ex.seed,
                max_seconds=min(SEARCH_SECONDS, left),
            )
        except JointPathError as exc:
            why.append(f"the whole figure's path cannot start: {exc}")
            if "start posture" in str(exc):
                break
            continue
        if path is None:
            why.append("the whole figure's path planner found no path")
            continue
        deeper = _deeper_than_at_the_goal(ex, t, pose, path)
        if deeper:
            why.append(deeper)
            continue
        params = list(path.params)

        def at(time_now: float, path=path, params=params) -> tuple[list[int], np.ndarray]:
            return params, path.values((time_now - t) / path.duration)

        return path.duration, at
    return "; ".join(why) or "no goal posture for the whole figure"


def _deeper_than_at_the_goal(ex: ExecutorState, t: float, pose: Pose, path: WholeBodyPath) -> str:
    """Why ``path`` will not do when its grasping hand's palm goes deeper into the object
    it grasps than at the path's end, by more than :data:`~posplan.motion.holding.PALM_DEPTH`
    (the grasp's contact lets the hand touch its object, not pass through it), else "".
    Sampled at every frame the path will take from ``t`` [s].
    """
    grasp = ex.holding.grasp_of(ex.schedule, t)
    if grasp is None or grasp.obj is None:
        return ""
    hand, obj = str(grasp.part), grasp.obj
    q = np.array(pose.q, dtype=float)
    params = list(path.params)
    frames = max(2, int(np.ceil(path.duration / ex.dt)) + 1)
    depths = []
    for tau in np.linspace(0.0, 1.0, frames):
        q[params] = path.values(float(tau))
        depths.append(ex.holding.capsule_depth(Pose(ex.body, q, hands=False), hand, obj))
    deepest, end = max(depths), depths[-1]
    if deepest <= end + PALM_DEPTH:
        return ""
    return (
        f"the whole figure's path takes the {hand} {deepest * 1000:.0f} mm into the {obj}, "
        f"{end * 1000:.0f} mm at its end"
    )


def _chain(ex: ExecutorState, m: Motion, t: float) -> tuple[float, Path] | str:
    """The goal posture solved clear of the scene and a path to it over the motion's chain:
    its duration [s] and postures by time, or why there is none.
    """
    pose = ex.poses[-1]
    body = ex.body
    pivot = m.pivot if m.pivot not in (None, "toes", "feet") else "pelvis"
    goal = (
        VectorGoal(str(m.part), m.direction, pivot=pivot)
        if m.primitive == "orient" and m.direction is not None
        else PointGoal(str(m.part), tuple(m.point or pose.point(str(m.part))), pivot=pivot)
    )
    field = ex.holding.field(ex.schedule, t)
    constraints = [FeetFixed(), Balance(), JointLimits()]
    if field is not None:
        constraints.append(BodyClearance("clearance", field, margin=0.01))
    try:
        problem = placement_problem(body, [goal], constraints, seed=pose.q)
    except ProblemError as exc:
        return f"the goal posture cannot be posed: {exc}"
    placement = ScipyIK(restarts=CHAIN_RESTARTS, comfort_iterations=0, seed=ex.seed).solve(problem)
    if not placement.ok:
        return f"no posture meets the goal clear of the scene ({placement.message})"
    chain = list(problem.active)
    if field is None:
        return "the scene is empty: nothing to plan around"
    clear = posture_checker(body, pose.q, chain, field, margin=DANGER)
    polygon = support_polygon(pose)

    def is_free(x: np.ndarray) -> bool:  # clear of the scene, and balanced (§3.3)
        if not clear(x):
            return False
        q = pose.q.copy()
        q[chain] = x
        return margin(Pose(body, q, hands=False).com()[:2], polygon) >= -1e-6

    try:
        path = plan_joint_path(
            pose.q[chain],
            placement.posture[chain],
            problem.lower,
            problem.upper,
            is_free,
            seed=ex.seed,
            max_seconds=SEARCH_SECONDS,
        )
    except JointPathError as exc:
        return f"the joint-space path planner cannot start: {exc}"
    if path is None:
        return "the joint-space path planner found no path"
    waypoints = path.waypoints
    legs = np.max(np.abs(np.diff(waypoints, axis=0)), axis=1)
    duration = max(SHORTEST_PATH, float(legs.sum()) / JOINT_SPEED)
    along = np.concatenate([[0.0], np.cumsum(legs)]) / max(float(legs.sum()), 1e-12)

    def at(time_now: float) -> tuple[list[int], np.ndarray]:
        s = minimum_jerk((time_now - t) / duration)
        return chain, np.array([np.interp(s, along, waypoints[:, j]) for j in range(len(chain))])

    return duration, at


def schedule_path(
    ex: ExecutorState, m: Motion, t: float, duration: float, at: Path
) -> tuple[str, ...]:
    """Put the path ``at`` of ``duration`` [s] in for motion ``m`` from ``t`` [s]: ``m``
    and the other motions running then (steps and walks apart) stop, the path runs, the
    others run again after it (at least :data:`SHORTEST`), what was to follow moves later.
    The actions put in. The path takes a whole number of frames (it holds its last posture
    for what is left of the last one), so that what follows keeps to the frames' times.
    """
    duration = math.ceil(duration / ex.dt - 1e-6) * ex.dt
    index = len(ex.schedule)
    moved = replace(
        m,
        index=index,
        start=t,
        end=t + duration,
        origin="replanned",
        action=m.action if m.action.endswith("(joint space)") else f"{m.action} (joint space)",
    )
    ex.paths[index] = at
    resumed = []
    for other in ex.running(t + ex.dt):
        if other.index == m.index or other.primitive in ("step", "walk"):
            continue
        stop(ex, other, t)
        resumed.append(other)
    stop(ex, m, t)
    delay(ex, t, t + duration - m.end)
    ex.schedule.append(moved)
    for other in resumed:
        remaining = max(other.end - t, SHORTEST) if other.end > t else SHORTEST
        again = replace(
            other,
            index=len(ex.schedule),
            start=t + duration,
            end=t + duration + remaining,
            origin="replanned",
        )
        ex.schedule.append(again)
    return (moved.action, *(o.action for o in resumed))


def stop(ex: ExecutorState, m: Motion, t: float) -> None:
    """End motion ``m`` at ``t`` in the executed chart (it ran up to there)."""
    ex.schedule[m.index] = replace(ex.schedule[m.index], end=max(t, ex.schedule[m.index].start))
    ex.tracks.pop(m.index, None)


def delay(ex: ExecutorState, t: float, dt: float) -> None:
    """Move every motion that starts at or after ``t`` later by ``dt`` [s] (if positive);
    a joint-space path keeps its time.
    """
    delay_later(ex.schedule, t, dt, keep=ex.paths)
