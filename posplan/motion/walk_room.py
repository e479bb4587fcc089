"""Which planned walks pass too near the scene to be walked straight (paper §2.1: a walk is
"a curved sequence of foot steps", with no route searched; §3.1, execution).

The planner's walk heads straight for its goal. Where that way runs along a table or a
shelf, the legs brush the part at every stride: the frames keep the thighs at the clearance
margin, the swing foot falls behind its arc, and the weight shift at last cannot keep both
balance and clearance. A walk whose straight way leaves the body less than :data:`ROOM`
beyond its own half width, anywhere but on the last :data:`ARRIVAL` of the way (the goal
itself is often at the part: the figure walks up to the table to reach), is better walked
round from its start (:func:`~posplan.motion.walking_instead.walk_round`) than found out
when the legs meet the part.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from posplan.motion.executed import Cycle
from posplan.motion.executor_state import ExecutorState
from posplan.motion.schedule import Motion
from posplan.world.environment import Environment
from posplan.world.ground_routes import floor_map

#: The room [m] a walk's way keeps beyond the body's half width (a stride's sway each side).
ROOM = 0.1
#: The last stretch [m] of the way that may come nearer (the walk up to the part).
ARRIVAL = 0.5
#: The spacing [m] of the points along the way that are checked.
SPACING = 0.05


def least_room(env: Environment, start: np.ndarray, goal: np.ndarray) -> float:
    """The least room [m] beyond the body's half width along the straight ground way from
    ``start`` to ``goal`` (x, y) [m], its last :data:`ARRIVAL` left out (inf when the way
    is shorter, or the scene has no parts).
    """
    start, goal = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    length = float(np.linalg.norm(goal - start))
    if length <= ARRIVAL or not env.scene.parts:
        return float("inf")
    s = np.linspace(0.0, 1.0 - ARRIVAL / length, max(2, int(length / SPACING) + 1))
    points = start + s[:, None] * (goal - start)
    fm = floor_map(env, np.vstack([start, goal]))
    free = fm.body & fm.feet
    if free.all():
        return float("inf")
    room = ndimage.distance_transform_edt(free) * fm.cell
    return float(room[fm.index(points)].min())


def cramped_walks(
    schedule: Sequence[Motion], env: Environment, pelvis: np.ndarray, since: float, until: float
) -> list[tuple[Motion, float]]:
    """The walks of ``schedule`` starting from ``since`` and before ``until`` [s] whose way
    from the pelvis's ground point ``pelvis`` leaves less than :data:`ROOM`, with that room.
    """
    out = []
    for m in schedule:
        if m.primitive != "walk" or m.point is None or not since - 1e-9 <= m.start < until - 1e-9:
            continue
        room = least_room(env, pelvis, np.asarray(m.point))
        if room < ROOM:
            out.append((m, room))
    return out


def walk_round_cramped(ex: ExecutorState, since: float, t: float) -> None:
    """A planning cycle at ``since`` [s], the last frame, when a walk starting before the
    frame at ``t`` passes too near the scene (:func:`cramped_walks`): it walks round
    (:func:`~posplan.motion.walking_instead.walk_round`), the cycle in ``ex.cycles`` (none
    when there is no way round: the walk then goes as planned). A walk is judged once, and
    only as the chart planned it (not a walk a cycle put in).
    """
    from posplan.motion.walking_instead import walk_round

    started = time.perf_counter()
    pelvis = ex.poses[-1].point("pelvis")
    found = [
        (m, room)
        for m, room in cramped_walks(ex.schedule, ex.env, pelvis, since, t)
        if m.index not in ex.walked and m.origin == "planned"
    ]
    if not found:
        return
    walk, room = found[0]
    ex.walked.add(walk.index)
    added, _ = walk_round(ex, walk, since)
    if not added:  # no way round: the walk goes as planned, and the monitor watches it
        return
    reason = (
        f"the way of {walk.action} leaves {room * 1000:.0f} mm of room from the scene, "
        f"less than {ROOM * 1000:.0f}"
    )
    seconds = time.perf_counter() - started
    ex.cycles.append(Cycle(since, reason, "pelvis", "footsteps", added, seconds, True))
