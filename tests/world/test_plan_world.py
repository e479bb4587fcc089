"""What the relations see of the planner's world (paper Table 6's *World*): its fluents as
compiled terms, picked by name and arity, and the figure where those fluents put it.
"""

from __future__ import annotations

import pytest
from helpers.relations import BODY, part, pos

from posplan.compiler.terms import Struct
from posplan.planner.simulated_world import SimulatedWorld
from posplan.world.environment import Environment, NoSceneError
from posplan.world.plan_world import fluents
from posplan.world.planned import environment_of, placed_at
from posplan.world.scene import paper_table_scene

FACTS = """
positioned-at(ag.pelvis, [0.5, 0.2, 0.9]).
positioned-at(ag.eyes, [0.6, 0.2, 1.2], extra).
aligned(forward-axis-of(ag.pelvis), [0.0, 1.0, 0.0]).
holding(ag, right_hand, block).
"""


def planned_world() -> SimulatedWorld:
    env = Environment.standing(paper_table_scene(), BODY, "ag")
    return SimulatedWorld.from_text(FACTS, environment=env)


def test_fluents_are_picked_by_name_and_arity_as_compiled_terms():
    w = planned_world()
    (at,) = fluents(w, "positioned-at", 2)
    assert at == Struct("positioned-at", (part("pelvis"), pos(0.5, 0.2, 0.9)))
    assert len(fluents(w, "positioned-at", 3)) == 1
    assert [f.args[0] for f in fluents(w, "aligned", 2)] == [
        Struct("forward-axis-of", (part("pelvis"),))
    ]
    assert fluents(w, "walked", 2) == []


def test_the_environment_of_a_world_is_the_figure_where_its_fluents_put_it():
    w = planned_world()
    env = environment_of(w, "under")
    assert list(env.ground_position) == pytest.approx([0.5, 0.2])
    assert env.facing_deg == pytest.approx(90.0)  # the forward axis aligned with +y
    assert list(placed_at(w, env, "pelvis")) == pytest.approx([0.5, 0.2, 0.9])
    assert placed_at(w, env, "eyes") is None  # positioned-at/3 is another fluent
    with pytest.raises(NoSceneError, match="`under`: this relation needs a scene"):
        environment_of(SimulatedWorld.from_text(FACTS), "under")
