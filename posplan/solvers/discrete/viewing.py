"""A posture for a viewing motion: the eyes moved to where the plan put them, the view
turned at the target (paper §2.2 rule 1, §3.2: the body lowered and bent, feet fixed, so
that the eyes see under what occludes the target).

The planner places the eyes symbolically (``move(Ag, Ag.toes, Ag.eyes, EyePos)``, then
``orient(Ag, Ag.waist, view-vector-of(Ag.eyes), ...)``); :func:`view_posture` asks the
positioner for a whole-figure posture that meets both, with the feet fixed, the balance, the
joint limits and the head kept clear of the scene, for the plan's key postures. Lengths are
metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from math import radians

import numpy as np

from posplan.body import Pose
from posplan.solvers.backend import Positioner
from posplan.solvers.goals import Balance, FeetFixed, JointLimits, PointGoal, VectorGoal
from posplan.solvers.problem import placement_problem
from posplan.world.environment import Environment

from .candidates import crouched
from .search import SAFETY, head_clearance

#: Seeds tried: (knee flexion, torso flexion) [rad]: a squat first (the eyes are lowered to
#: see under what hides the target), then a bend.
VIEW_SEEDS = ((2.0, 0.3), (0.3, 0.9))
#: How near the eyes must come to their planned place [m], and the view to the target [rad]
#: (inside the 60° view cone with room to spare).
EYE_TOLERANCE = 0.03
VIEW_TOLERANCE = radians(20.0)


def view_posture(
    env: Environment,
    eyes: Sequence[float],
    target: Sequence[float],
    positioner: Positioner,
    ignore: tuple[str, ...] = (),
) -> Pose | None:
    """A posture with the eyes at ``eyes`` [m] looking at ``target`` [m], the figure
    standing where ``env`` has it but turned to face the target; None when the positioner
    finds none clear of the scene (``ignore``: objects left out of the collision tests).
    """
    e, t = np.asarray(eyes, dtype=float), np.asarray(target, dtype=float)
    d = t - e
    if np.linalg.norm(d) < 1e-9:
        return None
    to_target = t[:2] - env.ground_position
    facing = float(np.degrees(np.arctan2(to_target[1], to_target[0])))
    base = env.moved(tuple(env.ground_position), facing)
    goals = [
        PointGoal("eyes", tuple(map(float, e)), pivot="toes", tolerance=EYE_TOLERANCE),
        VectorGoal(
            "view_vector",
            tuple(map(float, d / np.linalg.norm(d))),
            pivot="toes",
            tolerance=VIEW_TOLERANCE,
        ),
    ]
    constraints = [FeetFixed(), Balance(), JointLimits(), *head_clearance(env, ignore)]
    for knee, torso in VIEW_SEEDS:
        seed = crouched(env.body, base.q, knee, torso) if knee or torso else base.q
        answer = positioner.solve(placement_problem(env.body, goals, constraints, seed=seed))
        if not answer.ok:
            continue
        pose = answer.pose()
        if env.geometry.collision_free(pose, margin=SAFETY, ignore=ignore):
            return pose
    return None
