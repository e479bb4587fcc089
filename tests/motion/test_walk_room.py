"""Walks that pass too near the scene to be walked straight (posplan.motion.walk_room)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.execution_scenes import AGENT, environment

from posplan.motion.schedule import Motion
from posplan.motion.walk_room import ARRIVAL, ROOM, cramped_walks, least_room
from posplan.world.environment import Environment

#: A long table (0.75 m high) along the x axis, its near edge 0.25 m to the figure's left.
TABLE = """
[[object]]
name = "table"
kind = "furniture"
movable = false
position = [1.0, 0.6, 0.0]
  [[object.part]]
  name = "top"
  box = [2.0, 0.7, 0.04]
  at = [0.0, 0.0, 0.73]
  [[object.part]]
  name = "leg"
  box = [1.9, 0.6, 0.7]
  at = [0.0, 0.0, 0.35]
"""


@pytest.fixture(scope="module")
def table(tmp_path_factory) -> Environment:
    return environment(Path(tmp_path_factory.mktemp("walk_room")), "table", TABLE)


def _walk(goal: tuple[float, float], start: float = 0.0) -> Motion:
    action = f"walk(agent, [{goal[0]}, {goal[1]}, 0.93])"
    return Motion(0, "walk", action, start, start + 3.0, "pelvis", "toes", (*goal, 0.93))


def test_a_way_along_the_table_has_no_room_and_one_away_from_it_has(table: Environment) -> None:
    along = least_room(table, np.array([0.0, 0.05]), np.array([2.0, 0.05]))
    away = least_room(table, np.array([0.0, -0.2]), np.array([0.0, -2.0]))
    assert along < ROOM < away


def test_the_arrival_at_the_table_is_not_counted(table: Environment) -> None:
    # Up to the table's edge from 1.2 m out: only the last ARRIVAL comes near it.
    start, goal = np.array([1.0, -1.0]), np.array([1.0, 0.15])
    assert least_room(table, start, goal) >= ROOM
    assert least_room(table, start, goal + (0.0, ARRIVAL)) < ROOM  # into the table
    assert least_room(table, goal - (0.0, 0.1), goal) == float("inf")  # shorter than ARRIVAL


def test_an_empty_scene_leaves_every_way_room(tmp_path: Path) -> None:
    open_floor = environment(tmp_path, "open", "")
    assert least_room(open_floor, np.zeros(2), np.array([3.0, 0.0])) == float("inf")
    assert AGENT  # the figure of the scenes above


def test_only_the_walks_starting_in_the_window_are_judged(table: Environment) -> None:
    walk = _walk((2.0, 0.05), start=1.0)
    pelvis = np.array([0.0, 0.05, 0.93])
    assert cramped_walks([walk], table, pelvis, 0.0, 1.0) == []
    [(found, room)] = cramped_walks([walk], table, pelvis, 1.0, 1.05)
    assert found is walk and room < ROOM
    away = np.array([0.0, -0.2, 0.93])
    assert cramped_walks([_walk((0.0, -2.0), start=1.0)], table, away, 1.0, 1.05) == []
