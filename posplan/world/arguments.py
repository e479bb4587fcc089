"""The spatial relations' arguments (paper Table 5): compiled terms read as the scene's
positions, the agent's parts and the scene's objects, and values written back as terms.

A *position* argument is a list ``[x, y, z]`` (or ``[x, y]`` on the floor) [m], an object's
name (the centre of its bounding box, its default goal position: DESIGN.md §9), a part of the
agent (``ag.eyes``: the control point where the figure stands now), or a function of the
prelude that computes one (``ground-of(block)``). A *part* is ``Ag.Name``; an unbound agent
or part name is answered by binding it (the scene has one agent; a hand relation tries both
hands). An argument the relation cannot use is an error that names the relation, the
parameter and what was given.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from posplan.compiler.terms import CONS, PART, Struct, Term, Var, list_items, make_list
from posplan.compiler.writer import pretty
from posplan.errors import PosplanError, did_you_mean

if TYPE_CHECKING:
    from posplan.world.environment import Environment
    from posplan.world.scene import SceneObject

#: What a position argument may be, for messages.
POSITION_FORMS = "a position [x, y, z], an object's name, a part such as ag.eyes or ground-of(...)"
#: Functions that compute a position or a vector from their arguments, by name; filled in by
#: :mod:`posplan.world.functions` (which reads its own arguments with this module).
FUNCTIONS: dict[str, Callable[..., object]] = {}
#: Parts that are not control points but stand for a pair of them.
PAIRED_PARTS = {"toes": ("left_toes", "right_toes"), "feet": ("left_foot", "right_foot")}


class RelationError(PosplanError):
    """A spatial relation asked with an argument it cannot use."""


class NoValue(RelationError):
    """A function of the prelude has no value for these arguments (``direction-of`` two
    equal points, ``parallel`` with a zero vector): the relation asked with it has no answer
    rather than an error (the relations catch it where they are registered).
    """


class Param:
    """Which argument of which relation is being read: for messages."""

    def __init__(self, relation: str, name: str, index: int) -> None:
        self.relation, self.name, self.index = relation, name, index

    def error(self, expected: str, term: Term, hint: str = "") -> RelationError:
        got = "an unbound variable" if isinstance(term, Var) else f"`{pretty(term)}`"
        return RelationError(
            f"`{self.relation}`: argument {self.index} ({self.name}) must be {expected}, "
            f"not {got}{hint}"
        )

    def no_value(self, why: str) -> NoValue:
        """The function has no value: ``why`` says what is degenerate."""
        return NoValue(f"`{self.relation}` has no value: {why}")


def is_unbound(term: Term) -> bool:
    return isinstance(term, Var)


def number_list(term: Term) -> list[float] | None:
    """The numbers of a proper list of numbers, or None."""
    if not (isinstance(term, Struct) and term.name == CONS):
        return None
    items, tail = list_items(term)
    if tail != "[]" or not all(
        isinstance(i, int | float) and not isinstance(i, bool) for i in items
    ):
        return None
    return [float(i) for i in items]


def as_term(value: np.ndarray | Sequence[float] | float) -> Term:
    """A number or a vector [m] as a compiled term (a list of floats)."""
    if np.ndim(value) == 0:
        return float(value)  # type: ignore[arg-type]
    return make_list([float(v) for v in value])  # type: ignore[union-attr]


def position(env: Environment, p: Param, term: Term) -> np.ndarray:
    """A position argument (3,) [m]."""
    numbers = number_list(term)
    if numbers is not None:
        if len(numbers) not in (2, 3) or not all(np.isfinite(numbers)):
            raise p.error("a position [x, y, z] of finite numbers [m]", term)
        return np.array(numbers + [0.0] * (3 - len(numbers)))
    if isinstance(term, str):
        if term == env.agent:
            return env.pose.point("pelvis")
        return scene_object(env, p, term).centre
    if isinstance(term, Struct) and term.name == PART:
        return part_point(env, p, term)
    if isinstance(term, Struct) and term.name in FUNCTIONS:
        value = np.asarray(evaluate(env, p, term), dtype=float)
        if value.shape == (3,):
            return value
    raise p.error(POSITION_FORMS, term)


def vector(env: Environment, p: Param, term: Term) -> np.ndarray:
    """A vector or direction argument (3,): a list of numbers or a function's value."""
    numbers = number_list(term)
    if numbers is not None and len(numbers) in (2, 3) and all(np.isfinite(numbers)):
        return np.array(numbers + [0.0] * (3 - len(numbers)))
    if isinstance(term, Struct) and term.name in FUNCTIONS:
        value = np.asarray(evaluate(env, p, term), dtype=float)
        if value.shape == (3,):
            return value
    raise p.error("a vector [x, y, z] or a function such as forward-axis-of(ag.pelvis)", term)


def evaluate(env: Environment, p: Param, term: Struct) -> object:
    """The value of a function term, its arguments read as the function declares them."""
    fn = FUNCTIONS[term.name]
    arity = fn.__code__.co_argcount - 1  # type: ignore[attr-defined]
    if len(term.args) != arity:
        raise p.error(f"`{term.name}` with {arity} argument(s)", term)
    return fn(env, *term.args)


def points_of(env: Environment, p: Param, term: Term) -> tuple[np.ndarray, str | None]:
    """The points of a *thing* (n, 3) [m] and the object's name when it is one: every
    vertex of an object's parts (so its extent along any axis is exact for boxes and
    meshes), or the one point of a position.
    """
    if isinstance(term, str) and term != env.agent:
        obj = scene_object(env, p, term)
        return np.vstack([part.world_mesh.vertices for part in obj.parts]), obj.name
    return position(env, p, term)[None, :], None


def scene_object(env: Environment, p: Param, term: Term) -> SceneObject:
    """An object argument, by name."""
    if not isinstance(term, str):
        raise p.error("an object's name", term)
    obj = env.object_named(term)
    if obj is None:
        names = env.object_names()
        guess = did_you_mean(term, names)
        hint = f"; {guess}" if guess else f"; the scene has {_listed(names)}"
        raise p.error("an object of the scene", term, hint)
    return obj


def objects(env: Environment, p: Param, term: Term) -> list[tuple[SceneObject, Term]]:
    """An object argument, or every object (and its name to bind) when it is unbound."""
    if is_unbound(term):
        return [(o, o.name) for o in env.scene.objects]
    return [(scene_object(env, p, term), term)]


def agent(env: Environment, p: Param, term: Term) -> Term:
    """An agent argument: the scene's agent (bound to it when unbound)."""
    if is_unbound(term) or term == env.agent:
        return env.agent
    raise p.error(f"the agent `{env.agent}`", term, " (the scene has one agent)")


def parts(
    env: Environment,
    p: Param,
    term: Term,
    allowed: Sequence[str],
    choices: Sequence[str] | None = None,
) -> list[tuple[str, Term]]:
    """A part argument ``Ag.Name`` whose name is one of ``allowed``: (name, the part term
    with the agent and name bound) for it, or for each of ``choices`` (default: every
    allowed name) when the name is unbound.
    """
    if isinstance(term, str) and term in allowed:
        return [(term, term)]
    if not (isinstance(term, Struct) and term.name == PART):
        raise p.error(f"a part of the agent such as {env.agent}.{allowed[0]}", term)
    who = agent(env, p, term.args[0])
    name = term.args[1]
    if is_unbound(name):
        return [(n, Struct(PART, (who, n))) for n in (allowed if choices is None else choices)]
    if name not in allowed:
        raise p.error(f"one of the parts {_listed([f'{env.agent}.{a}' for a in allowed])}", term)
    return [(str(name), Struct(PART, (who, name)))]


def part_name(env: Environment, p: Param, term: Term, allowed: Sequence[str]) -> str:
    """A part argument that must be bound: its name, one of ``allowed``."""
    if isinstance(term, Struct) and term.name == PART and is_unbound(term.args[1]):
        raise p.error(f"a bound part such as {env.agent}.{allowed[0]}", term)
    return parts(env, p, term, allowed)[0][0]


def part_point(env: Environment, p: Param, term: Struct) -> np.ndarray:
    """Where the control point of a part term is now (3,) [m]."""
    agent(env, p, term.args[0])
    name = term.args[1]
    if name in PAIRED_PARTS:
        return np.mean([env.pose.point(n) for n in PAIRED_PARTS[name]], axis=0)
    if isinstance(name, str) and name in env.body.points:
        return env.pose.point(name)
    known = [*env.body.points, *PAIRED_PARTS]
    guess = did_you_mean(str(name), known)
    hint = f"; {guess}" if guess else ""
    raise p.error("a control point of the figure", term, hint)


def _listed(names: Sequence[str]) -> str:
    return ", ".join(f"`{n}`" for n in names) if names else "no objects"
