"""The object the hand goes to (solvers/discrete/search.py, target_object): the one whose
part holds the goal point, not the first whose bounding box does (paper §3.2: the target is
what collision discovery leaves out)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
from helpers.tasks import write_task

from posplan.pipeline.task_loading import load_task
from posplan.solvers.discrete.search import target_object

TASKS = Path(__file__).resolve().parents[1] / "data" / "tasks"

#: A ball on a counter against a wall, all turned by 38°: the wall's world-axis box, 4 m
#: long, holds the ball; the wall comes first in the file.
TURNED_WALL = """
[task]
goal = "pick-up(agent, ball)"
rules = ["paper_table.rules"]

[agent]
name = "agent"
position = [-0.67, -0.99]
facing = -78.5

[[object]]
name = "wall"
movable = false
position = [0.332, -1.779, 0.0]
yaw = -38.3
  [[object.part]]
  name = "body"
  box = [0.1, 4.0, 2.6]
  at = [0, 0, 1.3]

[[object]]
name = "ball"
position = [0.025, -1.457, 0.941]
  [[object.part]]
  name = "body"
  sphere = { radius = 0.108 }
  at = [0, 0, 0.108]
"""


def scene_of(path: Path) -> SimpleNamespace:
    return SimpleNamespace(scene=load_task(path).scene)


def test_a_turned_wall_whose_box_holds_the_object_is_not_the_target(tmp_path):
    env = scene_of(write_task(tmp_path, TURNED_WALL))
    wall = next(p for p in env.scene.parts if p.object == "wall")
    ball = np.array([0.025, -1.457, 0.941 + 0.108])
    assert np.all(wall.bounds[0] <= ball) and np.all(ball <= wall.bounds[1])  # the trap
    assert target_object(env, ball) == "ball"


def test_the_block_inside_a_fused_table_mesh_box_is_the_target():
    env = scene_of(TASKS / "paper_table_mesh.toml")
    block = next(p for p in env.scene.parts if p.object == "block")
    centre = block.pose[:3, 3]
    assert target_object(env, centre) == "block"


def test_a_point_in_no_part_has_no_target(tmp_path):
    env = scene_of(write_task(tmp_path, TURNED_WALL))
    assert target_object(env, np.array([5.0, 5.0, 0.5])) is None
