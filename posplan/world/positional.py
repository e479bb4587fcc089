"""The relations of where things are, one with respect to another (paper Table 5: under,
in front of, on top of; DESIGN.md §9): ``under``, ``on-top-of``, ``in-front-of``, ``left-of``
and ``right-of``, registered by :mod:`posplan.world.relations` with the others.

Each is called as ``implementation(world, *args)`` with compiled terms and answers the
argument tuples for which it holds. A *thing* is an object (all of it, or the centre of its
top or bottom face) or a position; lengths are metres, and a comparison is strict where the
docstring says "strictly", closed otherwise.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from posplan.compiler.terms import PART, Struct, Term, Var
from posplan.world import reach
from posplan.world.arguments import Param, objects, points_of, position, scene_object
from posplan.world.environment import Environment
from posplan.world.plan_world import PlanWorld
from posplan.world.planned import environment_of
from posplan.world.vertical import on_top, under_object

TOL = reach.TOLERANCE
Answers = list[tuple[Term, ...]]


def under(world: PlanWorld, thing: Term, above: Term) -> Answers:
    """``under(Thing, Above)``: the thing lies below a part of ``Above`` over it and not
    inside it (:func:`posplan.world.vertical.under_object`); an object by the centre of its
    top face. An unbound ``Thing`` or ``Above`` is answered with every object that fits.
    """
    env = environment_of(world, "under")
    return [
        (t, bound)
        for t, point, name in _things(env, Param("under", "Thing", 1), thing, top=True)
        for obj, bound in objects(env, Param("under", "Above", 2), above)
        if obj.name != name and under_object(point, obj)
    ]


def on_top_of(world: PlanWorld, thing: Term, below: Term) -> Answers:
    """``on-top-of(Thing, Below)``: the thing rests on an upper face of ``Below``
    (:func:`posplan.world.vertical.on_top`); an object by the centre of its bottom face. An
    unbound ``Thing`` or ``Below`` is answered with every object that fits.
    """
    env = environment_of(world, "on-top-of")
    return [
        (t, bound)
        for t, point, name in _things(env, Param("on-top-of", "Thing", 1), thing, top=False)
        for obj, bound in objects(env, Param("on-top-of", "Below", 2), below)
        if obj.name != name and on_top(point, obj)
    ]


def _side_relation(side: str) -> Callable[[PlanWorld, Term, Term], Answers]:
    relation = {"front": "in-front-of", "left": "left-of", "right": "right-of"}[side]

    def holds(world: PlanWorld, thing: Term, reference: Term) -> Answers:
        env = environment_of(world, relation)
        normal, offset, ref_name = _side_plane(
            env, Param(relation, "Reference", 2), reference, side
        )
        p = Param(relation, "Thing", 1)
        names = [o.name for o in env.scene.objects] if isinstance(thing, Var) else [thing]
        out = []
        for t in names:
            pts, name = points_of(env, p, t)
            if (name is None or name != ref_name) and float(np.min(pts @ normal)) > offset + TOL:
                out.append((t, reference))
        return out

    holds.__name__ = relation.replace("-", "_")
    holds.__doc__ = (
        f"``{relation}(Thing, Reference)``: all of the thing lies strictly beyond the "
        f"reference's {side} plane. For the agent (or one of its parts) the plane passes "
        "through the pelvis (the part) across the body's forward axis (or along it, for left "
        "and right); for an object it is seen from the agent: in front means nearer to the "
        "agent than all of the object, left and right are the agent's as it looks at the "
        "object's centre. An unbound Thing is answered with every object that is."
    )
    return holds


def _side_plane(env: Environment, p: Param, reference: Term, side: str):
    """The plane (unit normal, offset [m], object name) beyond which a thing is on ``side``
    of ``reference``: ``x · normal > offset``.
    """
    is_agent = reference == env.agent
    is_part = isinstance(reference, Struct) and reference.name == PART
    if is_agent or is_part:
        origin = position(env, p, reference)
        forward = reach.forward_axis(env.pose)
        ref_name = None
        ref_points = origin[None, :]
    else:
        obj = scene_object(env, p, reference)
        ref_points = np.vstack([part.world_mesh.vertices for part in obj.parts])
        forward = obj.centre - env.pose.point("pelvis")
        forward[2] = 0.0
        norm = float(np.linalg.norm(forward))
        forward = forward / norm if norm > 1e-9 else reach.forward_axis(env.pose)
        forward = -forward  # the object's front faces the agent
        ref_name = obj.name
    left = np.cross([0.0, 0.0, 1.0], forward)
    if not (is_agent or is_part):
        left = -left  # the agent's left as it faces the object
    normal = {"front": forward, "left": left, "right": -left}[side]
    return normal, float(np.max(ref_points @ normal)), ref_name


in_front_of = _side_relation("front")
left_of = _side_relation("left")
right_of = _side_relation("right")


def _things(env: Environment, p: Param, term: Term, top: bool):
    """(thing, reference point, object name or None) for a thing argument, or for every
    object when it is unbound: an object's point is the centre of its top (or bottom) face.
    """
    if isinstance(term, Var):
        return [_thing(env, p, o.name, top) for o in env.scene.objects]
    return [_thing(env, p, term, top)]


def _thing(env: Environment, p: Param, term: Term, top: bool):
    if isinstance(term, str) and term != env.agent:
        obj = scene_object(env, p, term)
        c = obj.centre.copy()
        c[2] = obj.bounds[1][2] if top else obj.bounds[0][2]
        return term, c, obj.name
    return term, position(env, p, term), None
