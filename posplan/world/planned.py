"""The figure as the plan has placed it so far (paper §3.1, Table 6: the simulated *World*
is "changed by the effects of the actions"), for the relations that must see it.

The environment's posture ``q`` is where the agent starts. The primitive motions a plan adds
leave fluents in the planner's world (prelude.rules): ``positioned-at(Ag.Part, Position)``
after ``move`` and ``walk``, ``aligned(Vector, Direction)`` after ``orient``. A viewing rule
that turns the head at a block, or lowers the eyes below a table top, then asks
``?holdat(within-view-of(Pos, Ag.eyes), T)``: the answer must come from the planned eyes and
view vector, not the standing ones. :func:`planned_sight` reads them from those fluents:

- the pelvis moved to a position (walking, stepping, lowering) carries the eyes with it;
- the forward axis aligned with a direction turns the figure about the pelvis to face it;
- the eyes moved to a position (a bend or squat to look under something) put them there;
- the view vector aligned with a direction points the eyes along it; ``direction-of(Ag.eyes,
  Pos)`` is taken from the planned eyes.

The positioner computes the joint angles later; here the placement is symbolic, as the
planner's is (§3.2 defers the real-valued posture to the solvers).

:func:`environment_of` is how every relation reaches the figure: the planner's world's
environment with the agent where the plan has put it so far (:func:`planned_body`).
"""

from __future__ import annotations

import numpy as np

from posplan.compiler.terms import PART, Struct, Term
from posplan.world.arguments import Param, RelationError, position, vector
from posplan.world.environment import Environment, NoSceneError
from posplan.world.plan_world import PlanWorld, fluents


def environment_of(world: PlanWorld, relation: str) -> Environment:
    """The environment of the planner's ``world``, the figure where the plan has put it
    so far (:func:`planned_body`); a relation asked without one explains that it needs a
    scene.
    """
    env = world.environment
    if env is None:
        raise NoSceneError(
            f"`{relation}`: this relation needs a scene: plan with a task file, whose "
            "objects and agent are what the spatial relations look at"
        )
    return planned_body(world, env)


def _is_part(term: Term, env: Environment, name: str) -> bool:
    return isinstance(term, Struct) and term.name == PART and term.args == (env.agent, name)


def placed_at(world: PlanWorld, env: Environment, part: str) -> np.ndarray | None:
    """Where the plan last put the agent's ``part`` [m], or None."""
    p = Param("positioned-at", "Position", 2)
    for fact in fluents(world, "positioned-at", 2):
        if _is_part(fact.args[0], env, part):
            try:
                return position(env, p, fact.args[1])
            except RelationError:
                return None
    return None


def _aligned(world: PlanWorld, env: Environment, function: str, part: str) -> Term | None:
    """The direction term the plan last aligned ``function(Ag.part)`` with, or None."""
    for fact in fluents(world, "aligned", 2):
        v = fact.args[0]
        if (
            isinstance(v, Struct)
            and v.name == function
            and len(v.args) == 1
            and _is_part(v.args[0], env, part)
        ):
            return fact.args[1]
    return None


def _direction(env: Environment, term: Term, eye: np.ndarray) -> np.ndarray | None:
    """A direction term as a unit vector; ``direction-of(Ag.eyes, X)`` from ``eye``."""
    p = Param("aligned", "Direction", 2)
    try:
        if (
            isinstance(term, Struct)
            and term.name == "direction-of"
            and len(term.args) == 2
            and _is_part(term.args[0], env, "eyes")
        ):
            d = position(env, p, term.args[1]) - eye
        else:
            d = vector(env, p, term)
    except RelationError:
        return None
    n = float(np.linalg.norm(d))
    return d / n if n > 1e-9 else None


def planned_body(world: PlanWorld, env: Environment) -> Environment:
    """``env`` with the figure's ground position and facing where the plan put them
    (``positioned-at(Ag.pelvis, P)`` and ``aligned(forward-axis-of(Ag.pelvis), D)``).
    """
    pelvis = placed_at(world, env, "pelvis")
    facing_term = _aligned(world, env, "forward-axis-of", "pelvis")
    facing = None
    if facing_term is not None:
        d = _direction(env, facing_term, env.pose.point("eyes"))
        if d is not None and np.hypot(d[0], d[1]) > 1e-9:
            facing = float(np.degrees(np.arctan2(d[1], d[0])))
    if pelvis is None and facing is None:
        return env
    ground = tuple(map(float, env.ground_position)) if pelvis is None else tuple(pelvis[:2])
    # Kept per place and heading: every relation of a reduction step asks for it again.
    cache = env._shared.setdefault("planned", {})
    key = (id(env), round(ground[0], 9), round(ground[1], 9), facing)
    if key not in cache:
        if len(cache) > 256:
            cache.clear()
        cache[key] = env.moved(ground, facing)
    return cache[key]


def planned_sight(world: PlanWorld, body: Environment) -> tuple[np.ndarray, np.ndarray]:
    """The eyes' position [m] and unit view vector after the motions planned so far;
    ``body`` is the planned environment (:func:`planned_body`, as
    :func:`environment_of` gives it).
    """
    env = body
    eye = body.pose.point("eyes")
    pelvis = placed_at(world, env, "pelvis")
    if pelvis is not None:  # a lowered (or raised) pelvis carries the eyes with it
        eye = eye + np.array([0.0, 0.0, pelvis[2] - body.pose.point("pelvis")[2]])
    moved = placed_at(world, env, "eyes")
    if moved is not None:
        eye = moved
    view = body.pose.vector("view_vector")
    view_term = _aligned(world, env, "view-vector-of", "eyes")
    if view_term is not None:
        d = _direction(env, view_term, eye)
        if d is not None and _turnable(body, d):
            view = d
    return eye, view


def _turnable(body: Environment, d: np.ndarray) -> bool:
    """Whether the head can turn the view to ``d`` without the feet moving: within the
    neck's and the torso's rotation about the vertical of the body's forward axis (a
    direction behind the body needs the body turned first, viewing.rules' second rule).
    """
    i = body.body.param_index
    limit = body.body.upper[i["neck.left_rotation"]] + body.body.upper[i["torso.left_rotation"]]
    f = body.pose.vector("forward_vector")
    if np.hypot(d[0], d[1]) < 1e-9 or np.hypot(f[0], f[1]) < 1e-9:
        return True  # straight up or down: no turn about the vertical
    angle = abs(np.arctan2(f[0] * d[1] - f[1] * d[0], f[0] * d[0] + f[1] * d[1]))
    return bool(angle <= limit + 1e-9)
