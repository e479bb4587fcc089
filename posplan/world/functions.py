"""The prelude's functions: values computed inside constraints and relations (paper Table 3,
Rule 1: ``maximum(parallel(forward-axis-of(Ag.pelvis), direction-of(ground-of(Ag.pelvis),
ground-of(GoalPos))))``).

Each takes the :class:`~posplan.world.environment.Environment` and its arguments as compiled
terms, read like a relation's (:mod:`posplan.world.arguments`), and returns a number, a vector
(3,) or a list of names. The planner hands the terms that hold them to the solvers untouched;
the relations evaluate them where a position or vector is expected
(``?within-view-of(ground-of(block), ag.eyes)``), and :mod:`posplan.world.relations`
registers each as a ``function`` plug-in that a solver can call.

A function is total: where its value is undefined (``direction-of`` two equal points) it
raises :class:`~posplan.world.arguments.NoValue`, which a relation answers as "no answer"
(:mod:`posplan.world.relations`), never an internal error.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from posplan.body import BodyError
from posplan.compiler.terms import Term
from posplan.compiler.writer import pretty
from posplan.world.arguments import FUNCTIONS, Param, part_name, position, vector

if TYPE_CHECKING:
    from posplan.world.environment import Environment

#: The control vector a part's forward axis is: the pelvis's forward vector for the body,
#: the view vector for the head, the hand vector (wrist to fingers) and the foot vector.
FORWARD_VECTORS = {
    "pelvis": "forward_vector",
    "torso": "forward_vector",
    "head": "view_vector",
    "eyes": "view_vector",
    "left_hand": "left_hand_vector",
    "right_hand": "right_hand_vector",
    "left_foot": "left_foot_vector",
    "right_foot": "right_foot_vector",
}


def ground_of(env: Environment, thing: Term) -> np.ndarray:
    """The vertical projection of a position onto the floor, (x, y, 0) [m]."""
    p = position(env, Param("ground-of", "Thing", 1), thing).copy()
    p[2] = 0.0
    return p


def direction_of(env: Environment, start: Term, end: Term) -> np.ndarray:
    """The unit direction from ``start`` to ``end`` (3,). Two equal points (within 1e-9 m:
    a goal straight over the pelvis, both projected to the ground) have none: a
    :class:`~posplan.world.arguments.NoValue`, so the relation asked with it has no answer.
    """
    a = position(env, Param("direction-of", "From", 1), start)
    b = position(env, Param("direction-of", "To", 2), end)
    d = b - a
    norm = float(np.linalg.norm(d))
    if not norm > 1e-9:  # also catches a NaN
        raise Param("direction-of", "To", 2).no_value(
            f"{pretty(end)} is where {pretty(start)} is, so there is no direction between them"
        )
    return d / norm


def forward_axis_of(env: Environment, part: Term) -> np.ndarray:
    """The forward axis of a part (unit, 3,), see :data:`FORWARD_VECTORS`."""
    name = part_name(env, Param("forward-axis-of", "Part", 1), part, list(FORWARD_VECTORS))
    return env.pose.vector(FORWARD_VECTORS[name])


def view_vector_of(env: Environment, part: Term) -> np.ndarray:
    """The view vector of the head or the eyes (unit, 3,)."""
    part_name(env, Param("view-vector-of", "Part", 1), part, ["eyes", "head"])
    return env.pose.vector("view_vector")


def parallel(env: Environment, a: Term, b: Term) -> float:
    """The cosine of the angle between two directions, in [−1, 1]: 1 when parallel."""
    u = vector(env, Param("parallel", "A", 1), a)
    v = vector(env, Param("parallel", "B", 2), b)
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if not (nu > 1e-12 and nv > 1e-12):
        zero = a if not nu > 1e-12 else b
        raise Param("parallel", "A", 1).no_value(f"{pretty(zero)} is a zero vector")
    return float(np.clip(np.dot(u, v) / (nu * nv), -1.0, 1.0))


def chain_between(env: Environment, pivot: Term, part: Term) -> list[str]:
    """The posture parameters that move ``part`` about ``pivot`` (the paper's pivot joint:
    "the base joint of the body linkage that is fixed while the control part is moving").
    """
    p = Param("chain-between", "Pivot", 1)
    name = part_name(env, Param("chain-between", "Part", 2), part, list(env.body.points))
    if not isinstance(pivot, str):
        raise p.error("a pivot such as shoulder, waist, pelvis or toes", pivot)
    joint = env.body.point(name).joint
    try:
        pivot_joint = env.body.pivot_joint(pivot, joint)
    except BodyError as exc:
        raise p.error("a pivot of the figure", pivot, f" ({exc})") from None
    return [env.body.params[i].name for i in env.body.chain(joint, pivot_joint)]


def distance(env: Environment, a: Term, b: Term) -> float:
    """The straight-line distance between two positions [m]."""
    pa = position(env, Param("distance", "A", 1), a)
    return float(np.linalg.norm(position(env, Param("distance", "B", 2), b) - pa))


FUNCTIONS.update(
    {
        "ground-of": ground_of,
        "direction-of": direction_of,
        "forward-axis-of": forward_axis_of,
        "view-vector-of": view_vector_of,
        "parallel": parallel,
        "chain-between": chain_between,
        "distance": distance,
    }
)
