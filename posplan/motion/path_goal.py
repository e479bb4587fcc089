"""The goal posture of a whole-figure joint-space path, where the feet stand now (paper §3.2:
the fall-back to a path planner, which needs the posture it is to reach; §3.3: the feet fixed
and the centre of mass over them).

The plan's key posture (:mod:`posplan.motion.guide`) is balanced and clear of the scene, but it
stands its feet where the planner put them: execution's feet may stand elsewhere (a walk
replanned, a step taken shorter) and the key posture may sit on a joint limit. So
:func:`goal_postures` offers the path its goals one by one, the best first:

1. **the key posture moved** level and turned about the vertical
   (:func:`key_where_the_feet_are`) so that its feet's midpoint and heading are the
   figure's now, when the motion's part still comes within
   :data:`~posplan.motion.guide.KEY_REACH` of its goal there, or is the pelvis (whose goal
   is where the posture lowers it over the feet, wherever they stand);
2. **solved from the key posture moved**: the motion's goal with the standing constraints of a
   frame (:class:`~posplan.motion.frame_solve.FrameSolver`: the feet where they stand now, the
   balance, the joint limits, the clearance), over the whole figure, the descent starting
   from the key posture moved (its way of bending kept where it can be);
3. **solved from the posture now**, the same problem started where the figure is (a key
   posture of another place, or none).

A solve counts when it meets the goal within :data:`GOAL_TOLERANCE` and every standing
constraint; else the next is tried, and the reasons are kept for the one line that says why
none was found.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from posplan.body import Body, Pose
from posplan.motion.footsteps import foot_placement
from posplan.motion.frame_solve import FrameSolver, Stance
from posplan.motion.guide import KEY_REACH
from posplan.motion.schedule import Motion
from posplan.motion.whole_body_path import figure_params
from posplan.solvers.goals import CapsuleField, Goal, PointGoal, VectorGoal

__all__ = ["GOAL_ITERATIONS", "GOAL_TOLERANCE", "goal_postures", "key_where_the_feet_are"]

#: Descent iterations a goal posture's solve may take (a frame takes 60 from the frame
#: before; a goal starts farther away).
GOAL_ITERATIONS = 150
#: How far [m] a goal posture's part may miss the motion's point (half the monitor's miss at
#: a motion's end: the motion, resumed after the path, takes up the rest); [rad] for a
#: vector, 1 degree.
GOAL_TOLERANCE, VECTOR_TOLERANCE = 0.005, math.radians(1.0)


def key_where_the_feet_are(pose: Pose, key: np.ndarray) -> np.ndarray:
    """The key posture ``key`` moved level and turned about the vertical (the pelvis's
    ``x``, ``y`` and ``yaw``: the figure moved as one rigid body) so that its feet's midpoint
    and mean heading are those of ``pose`` [m], [rad].
    """
    body = pose.body
    q = np.array(key, dtype=float)
    there = Pose(body, q, hands=False)
    mid_key, heading_key = _feet_frame(there)
    mid_now, heading_now = _feet_frame(pose)
    turn = math.remainder(heading_now - heading_key, math.tau)
    c, s = math.cos(turn), math.sin(turn)
    index = body.param_index
    x, y = q[index["Hips.x"]] - mid_key[0], q[index["Hips.y"]] - mid_key[1]
    q[index["Hips.x"]] = mid_now[0] + c * x - s * y
    q[index["Hips.y"]] = mid_now[1] + s * x + c * y
    q[index["Hips.yaw"]] += turn
    return q


def _feet_frame(pose: Pose) -> tuple[np.ndarray, float]:
    """The midpoint (x, y) [m] of the feet of ``pose`` and their mean heading [rad]."""
    left, right = foot_placement(pose, "left"), foot_placement(pose, "right")
    mid = 0.5 * (np.asarray(left.position) + np.asarray(right.position))
    heading = math.atan2(
        math.sin(left.heading) + math.sin(right.heading),
        math.cos(left.heading) + math.cos(right.heading),
    )
    return mid, heading


def motion_goal(m: Motion, pose: Pose) -> Goal:
    """The goal motion ``m`` ends in, as the positioner takes it: a vector goal for an
    ``orient``, else its part's point goal (where the part is, when ``m`` names no point).
    """
    if m.primitive == "orient" and m.direction is not None:
        direction = tuple(float(v) for v in m.direction)
        return VectorGoal(
            str(m.part), direction, pivot=m.pivot or "", tolerance=VECTOR_TOLERANCE, name=m.action
        )
    point = m.point if m.point is not None else pose.point(str(m.part))
    target = tuple(float(v) for v in point)
    return PointGoal(
        str(m.part), target, pivot=m.pivot or "", tolerance=GOAL_TOLERANCE, name=m.action
    )


def goal_postures(
    body: Body,
    pose: Pose,
    key: np.ndarray | None,
    m: Motion,
    field: CapsuleField | None,
    why: list[str],
) -> Iterator[np.ndarray]:
    """The goal postures for a whole-figure path of motion ``m`` from ``pose`` (module
    docstring), the best first; ``key`` is the plan's key posture ``m`` ends in (None: none).
    Why a candidate was left out, or its solve failed, is appended to ``why`` (the caller
    adds why a path could not reach one).
    """
    seeds = []
    if key is not None:
        moved = key_where_the_feet_are(pose, key)
        seeds.append(("the key posture", moved))
        off = 0.0
        if m.primitive == "move" and m.point is not None and m.part in body.points:
            part = Pose(body, moved, hands=False).point(str(m.part))
            off = float(np.linalg.norm(part - np.asarray(m.point, dtype=float)))
        if off <= KEY_REACH or m.part == "pelvis":  # the pelvis's goal is the posture's
            yield moved
        else:
            why.append(f"the key posture, where the feet stand, is {1e3 * off:.0f} mm off the goal")
    seeds.append(("the posture now", pose.q))
    solver = FrameSolver(body, iterations=GOAL_ITERATIONS, stall=None)
    goal = motion_goal(m, pose)
    for name, seed in seeds:
        # The feet stand, and the balance is kept, where ``pose`` has them.
        solution = solver.solve(pose.q, [goal], Stance(), field, figure_params(body), start=seed)
        if solution.ok:
            yield np.array(solution.q, dtype=float)
        else:
            why.append(f"the goal posture solved from {name}: {solution.message}")
