"""What the spatial relations see of the planner's world (paper §3.1, Table 6: the simulated
*World*, "changed by the effects of the actions"): the environment it carries and the ground
fluents the plan has added so far, as compiled terms.

The planner's :class:`~posplan.planner.simulated_world.SimulatedWorld` is one; the
relations are called with it (:mod:`posplan.world.relations`). The world layer comes before
the planner (DESIGN.md §3), so it names what it reads here rather than importing the planner.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

from posplan.compiler.terms import Struct, Term

if TYPE_CHECKING:
    from posplan.world.environment import Environment


class PlanWorld(Protocol):
    """A world of ground fluents that may carry an environment (None: planning without a
    scene, so that a spatial relation explains that it needs one).
    """

    @property
    def environment(self) -> Environment | None: ...

    def all_facts(self) -> list[Term]:
        """Every ground fluent, as a compiled term."""
        ...


def fluents(world: PlanWorld, name: str, arity: int) -> list[Term]:
    """The world's ground fluents ``name/arity`` (``positioned-at``/2), as compiled terms.

    A plan's world holds a handful of fluents (the initial state and the effects of a few
    motions), so reading them all and keeping the wanted ones costs little.
    """
    return [
        f
        for f in world.all_facts()
        if isinstance(f, Struct) and f.name == name and len(f.args) == arity
    ]
