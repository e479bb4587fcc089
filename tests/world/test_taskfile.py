"""Task files: a good file becomes the expected scene and agent (its mistakes are in
``test_taskfile_errors.py``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from helpers.tasks import TASKS, write_task

from posplan.world.scene import paper_table_scene, pose_matrix
from posplan.world.task import Task
from posplan.world.taskfile import load_task

# -- a good file ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper() -> Task:
    return load_task(TASKS / "paper_table.toml")


def test_paper_task_fields(paper):
    assert paper.goal == "pick-up(agent, block)"
    assert paper.rules == ((TASKS / "paper_table.rules").resolve(),)
    assert paper.rules[0].is_absolute() and paper.rules[0].is_file()
    assert paper.description == "pick up the block under the table"
    assert paper.solver is None and paper.seed is None
    a = paper.agent
    assert (a.name, a.sex, a.stature, a.mass, a.percentile) == ("agent", "male", 1.75, 75.0, None)
    assert a.position == (0.0, 0.0) and a.facing_deg == 0.0 and a.profiles == ()


def test_paper_scene_poses_and_bounds(paper):
    scene = paper.scene
    assert [o.name for o in scene.objects] == ["table", "block"]
    table, block = scene.objects
    assert [p.name for p in table.parts] == ["top", "leg1", "leg2", "leg3", "leg4"]
    assert np.allclose(table.pose, pose_matrix((1.0, 0.0, 0.0)))
    assert (table.kind, table.movable, block.kind, block.movable) == (
        "furniture",
        False,
        "toy",
        True,
    )
    # The top and the block are where the scene model's own paper table puts them.
    model = paper_table_scene()
    for key in ("table.top", "block.body"):
        assert np.allclose(scene.part(key).pose, model.part(key).pose)
        assert scene.part(key).size == model.part(key).size
    leg1 = scene.part("table.leg1")
    assert leg1.kind == "cylinder" and leg1.size == (0.03, 0.71)
    assert np.allclose(leg1.pose[:3, 3], [1.55, 0.35, 0.355])
    assert np.allclose(leg1.bounds, [[1.52, 0.32, 0.0], [1.58, 0.38, 0.71]])
    assert np.allclose(table.bounds, [[0.4, -0.4, 0.0], [1.6, 0.4, 0.75]])
    assert leg1.where == f"{TASKS / 'paper_table.toml'}: object 'table', part 'leg1'"


def test_object_yaw_composes_with_part_pose(tmp_path):
    path = write_task(
        tmp_path,
        """
[task]
goal = "reach(agent, shelf)"
[[object]]
name = "shelf"
position = [1.0, 2.0, 0.0]
yaw = 90
  [[object.part]]
  name = "board"
  box = [0.4, 0.2, 0.1]
  at = [0.5, 0.0, 0.1]
  [[object.part]]
  name = "rail"
  cylinder = { radius = 0.01, height = 0.4 }
  at = [0.0, 0.0, 0.5]
  rpy = [0, 90, 0]
  [[object.part]]
  name = "knob"
  sphere = { radius = 0.02 }
  at = [0.2, 0.0, 0.3]
""",
    )
    scene = load_task(path).scene
    board, rail, knob = scene.object("shelf").parts
    # yaw 90°: the object's +x is the world's +y.
    assert np.allclose(board.pose[:3, 3], [1.0, 2.5, 0.1])
    assert np.allclose(board.bounds, [[0.9, 2.3, 0.05], [1.1, 2.7, 0.15]])
    assert np.allclose(board.pose, pose_matrix((1, 2, 0), (0, 0, 90)) @ pose_matrix((0.5, 0, 0.1)))
    # pitch 90° lays the rail's axis along the object's x, so along the world's y.
    assert np.allclose(rail.pose[:3, 2], [0.0, 1.0, 0.0])
    assert np.allclose(rail.bounds[:, 1], [1.8, 2.2])
    assert np.allclose(knob.pose[:3, 3], [1.0, 2.2, 0.3]) and knob.size == (0.02,)


@pytest.mark.parametrize("suffix", [".stl", ".obj"])
def test_mesh_part_loaded_scaled_and_placed(tmp_path, suffix):
    trimesh.creation.box(extents=(0.2, 0.4, 0.2)).export(tmp_path / f"crate{suffix}")
    path = write_task(
        tmp_path,
        f"""
[task]
goal = "reach(agent, crate)"
[[object]]
name = "crate"
position = [2.0, 0.0, 0.0]
  [[object.part]]
  name = "body"
  mesh = "crate{suffix}"
  scale = [1.0, 0.5, 2.0]
  at = [0.0, 0.0, 0.2]
""",
    )
    part = load_task(path).scene.part("crate.body")
    assert part.kind == "mesh" and part.size == () and len(part.mesh.faces) == 12
    assert np.allclose(part.mesh.extents, [0.2, 0.2, 0.4])  # scaled in the part's frame
    assert np.allclose(part.bounds, [[1.9, -0.1, 0.0], [2.1, 0.1, 0.4]])


def test_mesh_table_has_the_paper_tables_bounds(paper):
    mesh_task = load_task(TASKS / "paper_table_mesh.toml")
    body = mesh_task.scene.part("table.body")
    assert body.kind == "mesh" and len(body.world_mesh.split(only_watertight=False)) == 5
    assert np.allclose(body.bounds, paper.scene.object("table").bounds, atol=1e-6)


def test_defaults_and_extras(tmp_path):
    path = write_task(
        tmp_path,
        """
[task]
goal = "look-at(agent, lamp)"
solver = "scipy-ik"
seed = 7
[agent]
name = "ann"
sex = "female"
percentile = 5
facing = 90
profiles = ["weak-waist"]
[[object]]
name = "lamp"
position = [2.0, 0.0, 0.0]
  [[object.part]]
  name = "bulb"
  sphere = { radius = 0.1 }
""",
    )
    task = load_task(path)
    assert (task.solver, task.seed, task.rules, task.description) == ("scipy-ik", 7, (), "")
    a = task.agent
    assert (a.name, a.sex, a.percentile, a.position) == ("ann", "female", 5.0, (0.0, 0.0))
    assert a.stature == pytest.approx(1.628 - 1.6449 * 0.0642, abs=1e-3)  # ANSUR II P5
    assert a.facing_rad == pytest.approx(math.pi / 2) and a.profiles == ("weak-waist",)
    lamp = task.scene.object("lamp")
    assert (lamp.kind, lamp.movable) == (None, True)  # movable unless marked fixed
    assert np.allclose(lamp.parts[0].pose[:3, 3], [2.0, 0.0, 0.0])


def test_agent_standing_pose_follows_position_and_facing(tmp_path):
    path = write_task(
        tmp_path, '[task]\ngoal = "a"\n[agent]\nposition = [-1.0, 2.0]\nfacing = 90\n'
    )
    agent = load_task(path).agent
    neutral = agent.body()
    from posplan.body.kinematics import Pose

    home = Pose(neutral, neutral.neutral())
    pose = agent.standing_pose(neutral)
    # The left hand of a figure facing +x is at +y; turned to face +y, it is at −x.
    offset = home.point("left_hand") - home.point("pelvis")
    turned = pose.point("left_hand") - pose.point("pelvis")
    assert np.allclose(turned, [-offset[1], offset[0], offset[2]], atol=1e-9)
    assert np.allclose(pose.point("pelvis")[:2] - home.point("pelvis")[:2], [-1.0, 2.0])
