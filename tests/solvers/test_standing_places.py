"""Where the standing figure may be placed for a hand to reach (paper Rule 2, Table 4; Table 5's
horizontal reach and minimum walking): ``position-of(-Position, Ag.pelvis, Condition)`` keeps
out the places a wall cuts off from the goal, and the big table's ball is reached only from the
side it lies near; where the agent already stands comes first, and a bound place is checked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.relations import BODY, part, pos, values, world

from posplan.compiler.terms import PART, Struct, Var
from posplan.planner.simulated_world import SimulatedWorld
from posplan.solvers.placing_relations import position_of
from posplan.world import reach
from posplan.world.arguments import RelationError
from posplan.world.environment import Environment
from posplan.world.scene import Scene, SceneObject, box
from posplan.world.taskfile import load_task

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HANDS = ("right_hand", "left_hand")


def horizontal(goal, hand: str, agent: str = "ag") -> Struct:
    return Struct("within-horizontal-reach", (goal, Struct(PART, (agent, hand))))


def places(w: SimulatedWorld, goal, hand: str) -> list[np.ndarray]:
    agent = w.environment.agent
    pelvis, condition = Struct(PART, (agent, "pelvis")), horizontal(goal, hand, agent)
    return [np.array(values(a[0])) for a in position_of(w, Var(0), pelvis, condition)]


def test_a_place_the_wall_cuts_off_from_the_goal_is_not_answered(rel):
    # A 2.6 m wall 1 m ahead, the goal just beyond it: standing before the wall, the goal
    # is within the arm's ground distance, but the hand would have to pass through the wall.
    wall = box("wall", "body", (0.1, 4.0, 2.6), (1.0, 0.0, 1.3))
    w = world(Scene((SceneObject("wall", (wall,)),)))
    goal = np.array([1.3, 0.0, 1.0])
    near = w.environment.moved((0.7, 0.0), 0.0)  # before the wall, facing the goal
    assert near.geometry.collision_free(near.pose)
    assert reach.within_horizontal_reach(BODY, near.pose, "right_hand", goal)
    found = places(w, pos(*goal), "right_hand")
    assert found and all(p[0] > 1.05 for p in found)  # only on the wall's far side
    # Asked for a bound place before the wall: no.
    condition = horizontal(pos(*goal), "right_hand")
    assert position_of(w, pos(0.7, 0.0, 0.93), part("pelvis"), condition) == []


def test_a_goal_inside_an_open_bin_is_reached_from_above_its_walls(rel):
    # Every horizontal line to the goal meets a wall of the bin; one from over the pelvis
    # down into the open top does not.
    walls = (
        box("bin", "floor", (0.4, 0.4, 0.02), (1.0, 0.0, 0.01)),
        box("bin", "front", (0.02, 0.4, 0.3), (0.81, 0.0, 0.15)),
        box("bin", "back", (0.02, 0.4, 0.3), (1.19, 0.0, 0.15)),
        box("bin", "left", (0.4, 0.02, 0.3), (1.0, 0.19, 0.15)),
        box("bin", "right", (0.4, 0.02, 0.3), (1.0, -0.19, 0.15)),
    )
    w = world(Scene((SceneObject("bin", walls),)))
    found = places(w, pos(1.0, 0.0, 0.15), "right_hand")
    assert found
    assert all(np.hypot(p[0] - 1.0, p[1]) > 0.2 for p in found)  # outside the bin


def test_the_big_tables_ball_is_reached_from_the_side_it_lies_near(rel):
    env = Environment.from_task(load_task(EXAMPLES / "big_table" / "task.toml"))
    w = SimulatedWorld(environment=env)
    table, ball = env.scene.object("table"), env.scene.object("ball").centre
    found = [p for hand in HANDS for p in places(w, pos(*ball), hand)]
    assert found
    assert all(p[1] > table.bounds[1][1] for p in found)  # beside the +y long side
    # On the table's long axis, 0.6 m in from both sides, no place clear of the table
    # has it within a hand's horizontal reach: the task fails at once rather than search.
    axis = np.array([ball[0], 0.0, ball[2]])
    assert all(places(w, pos(*axis), hand) == [] for hand in HANDS)


def test_the_shelf_box_is_reached_from_before_the_worktop(rel):
    env = Environment.from_task(load_task(EXAMPLES / "shelf" / "reachable.toml"))
    w = SimulatedWorld(environment=env)
    box_centre = env.scene.object("box").centre
    front = env.scene.object("worktop").bounds[0][0]
    found = places(w, pos(*box_centre), "right_hand")
    assert found and all(p[0] < front for p in found)  # never behind the wall


# --- position-of (paper Rule 2) -----------------------------------------------------------


def test_position_of_puts_the_pelvis_where_the_hand_reaches_the_block(rel):
    w = world()
    condition = Struct("within-horizontal-reach", ("block", part("right_hand")))
    answers = position_of(w, Var(0), part("pelvis"), condition)
    assert answers and all(a[1:] == (part("pelvis"), condition) for a in answers)
    x, y, z = values(answers[0][0])
    env = w.environment.moved((x, y), None)
    block = w.environment.scene.object("block").centre
    facing = np.degrees(np.arctan2(block[1] - y, block[0] - x))
    there = w.environment.moved((x, y), facing)
    assert reach.within_horizontal_reach(BODY, there.pose, "right_hand", block)
    assert there.geometry.collision_free(there.pose)  # not standing in the table
    assert z == pytest.approx(env.pose.point("pelvis")[2])
    # Straight towards the block the pelvis would stand under the top: it goes around.
    assert abs(y) > 0.4


def test_position_of_answers_where_the_agent_stands_when_it_already_reaches(rel):
    w = world(Scene())
    condition = Struct(
        "within-horizontal-reach", (pos(0.4, -0.2, 1.0), Struct(PART, ("ag", Var(0))))
    )
    first = position_of(w, Var(1), part("pelvis"), condition)[0]
    assert values(first[0])[:2] == [0.0, 0.0]
    # A bound position is checked, not searched.
    assert position_of(w, pos(5.0, 0.0, 0.93), part("pelvis"), condition) == []


def test_position_of_names_a_condition_it_does_not_know(rel):
    condition = Struct("within-view-of", ("block", part("eyes")))
    with pytest.raises(RelationError, match=r"argument 3 \(Condition\) must be a condition posi"):
        position_of(world(), Var(0), part("pelvis"), condition)
