"""Task files: a good file becomes the expected scene and agent; every mistake gets one
message naming the file, the entry and the field.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

from posplan.errors import PosplanError
from posplan.world.scene import paper_table_scene, pose_matrix
from posplan.world.taskfile import Task, TaskError, load_task

TASKS = Path(__file__).resolve().parents[1] / "data" / "tasks"
PAPER = (TASKS / "paper_table.toml").read_text(encoding="utf-8")


def write_task(folder: Path, text: str, name: str = "task.toml") -> Path:
    """``text`` as a task file in ``folder``, beside the rule file the paper's task names."""
    shutil.copy(TASKS / "paper_table.rules", folder / "paper_table.rules")
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def paper_with(old: str, new: str) -> str:
    assert old in PAPER, old
    return PAPER.replace(old, new, 1)


def error_of(path: Path) -> TaskError:
    with pytest.raises(TaskError) as info:
        load_task(path)
    return info.value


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
    assert (lamp.kind, lamp.movable) == (None, False)
    assert np.allclose(lamp.parts[0].pose[:3, 3], [2.0, 0.0, 0.0])


def test_agent_standing_pose_follows_position_and_facing(tmp_path):
    path = write_task(tmp_path, '[task]\ngoal = "a"\n[agent]\nposition = [-1.0, 2.0]\n'
                      "facing = 90\n")  # fmt: skip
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


# -- errors in files of their own ------------------------------------------------------------

BROKEN = {
    "syntax.toml": "{path}:6:9: TOML syntax error: expected '=' after a key in a key/value pair",
    "negative_radius.toml": "{path}: object 'table', part 'leg1': cylinder.radius must be "
    "positive, got -0.03",
    "unknown_field.toml": "{path}: [agent]: unknown field 'statur'; did you mean 'stature'?",
    "missing_mesh.toml": "{path}: object 'chair', part 'body': mesh file 'meshes/chair.obj' not "
    "found (looked for {folder}/meshes/chair.obj)",
    "agent_inside.toml": "{path}: [agent]: position [1.0, 0.0] stands inside object 'table': "
    "the agent's vertical axis passes through its part 'top'",
    "overlap.toml": "{path}: object 'block', part 'body': interpenetrates object 'table', part "
    "'top' by 5.0 mm; objects may touch (within 1 mm) but not overlap",
    "bad_goal.toml": "{path}: [task]: goal 'pick-up(agent, block' does not parse: at 1:8: this "
    "`(` is not closed: the clause ends first, at 1:21",
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_broken_file_message(name):
    path = TASKS / "broken" / name
    error = error_of(path)
    assert str(error) == BROKEN[name].format(path=path, folder=path.parent)
    assert isinstance(error, PosplanError) and error.exit_code == 2
    assert error.path == str(path)


def test_syntax_error_carries_line_column_and_caret():
    error = error_of(TASKS / "broken" / "syntax.toml")
    assert (error.line, error.column, error.source_line) == (6, 9, "stature 1.75")
    assert error.render().splitlines()[1:] == ["    6 | stature 1.75", "      |         ^"]


def test_syntax_error_at_end_of_document(tmp_path):
    error = error_of(write_task(tmp_path, '[task]\ngoal = "pick-up(agent, block)"\nrules = [\n'))
    # tomllib says "at end of document"; the message points after the last character written.
    assert str(error) == f"{tmp_path / 'task.toml'}:3:10: TOML syntax error: invalid value"
    assert error.source_line == "rules = ["


def test_missing_file_and_folder(tmp_path):
    assert str(error_of(tmp_path / "none.toml")) == f"{tmp_path / 'none.toml'}: no such file"
    assert str(error_of(tmp_path)) == f"{tmp_path}: is a folder, not a task file"


def test_goal_error_keeps_the_parsers_hint():
    error = error_of(TASKS / "broken" / "bad_goal.toml")
    assert (error.entry, error.field, error.hint) == (
        "[task]",
        "goal",
        "close it with `)` before the final `.`",
    )
    assert error.render().splitlines()[1] == "      = help: close it with `)` before the final `.`"


# -- one mistake at a time in the paper's task ----------------------------------------------

# fmt: off
EDITS = [
    # (text in paper_table.toml, replacement, the message after "task.toml: ")
    ('goal = "pick-up(agent, block)"', "rules2 = []",
     "[task]: unknown field 'rules2'; did you mean 'rules'?"),
    ('goal = "pick-up(agent, block)" ', "",
     "[task]: goal is missing; write the task's goal in the rule language, e.g. goal = "
     '"pick-up(agent, block)"'),
    ('goal = "pick-up(agent, block)"', 'goal = "  "',
     '[task]: goal is empty; write e.g. goal = "pick-up(agent, block)"'),
    ('goal = "pick-up(agent, block)"', "goal = 3",
     "[task]: goal must be a string, got 3"),
    ('goal = "pick-up(agent, block)"', 'goal = "p(X) :- q(X)"',
     "[task]: goal 'p(X) :- q(X)' does not parse: at 1:1: a goal is one term, not a rule"),
    ('rules = ["paper_table.rules"]', 'rules = ["nope.rules"]',
     "[task]: rules[0] 'nope.rules': no such file (looked for {folder}/nope.rules)"),
    ('rules = ["paper_table.rules"]', 'rules = "paper_table.rules"',
     "[task]: rules must be a list of file names, got 'paper_table.rules'"),
    ('rules = ["paper_table.rules"]', 'solver = "scipy_ik"',
     "[task]: unknown solver 'scipy_ik'; did you mean 'scipy-ik'? (`posplan solvers` lists "
     "them: {solvers})"),
    ('rules = ["paper_table.rules"]', "seed = -1",
     "[task]: seed must be a non-negative integer, got -1"),
    ('rules = ["paper_table.rules"]', "seed = true",
     "[task]: seed must be a non-negative integer, got true"),
    ("stature = 1.75", "statur = 1.75",
     "[agent]: unknown field 'statur'; did you mean 'stature'?"),
    ("mass = 75.0 ", 'mass = "heavy" ',
     "[agent]: mass must be a number [kg], got 'heavy'"),
    ("stature = 1.75 ", "stature = nan ",
     "[agent]: stature: expected a finite number, got nan"),
    ("stature = 1.75 ", "stature = 3 ",
     "[agent]: stature: expected metres between 0.5 and 2.6, got 3"),
    ("mass = 75.0 ", "mass = 5.0 ",
     "[agent]: mass: expected kilograms between 10 and 400, got 5"),
    ('sex = "male"', 'sex = "m"',
     "[agent]: sex: expected 'male' or 'female', got 'm'"),
    ('sex = "male"', "percentile = 100",
     "[agent]: percentile: expected a value between 0 and 100, got 100"),
    ('name = "agent"', 'name = "Agent"',
     "[agent]: name 'Agent' is not a name of the rule language: start with a lowercase "
     "letter, then letters, digits, '_' or single '-' between words"),
    ("position = [0.0, 0.0] ", "position = [0.0, 0.0, 0.0] ",
     "[agent]: position must be a list of 2 numbers [m], got [0.0, 0.0, 0.0]"),
    ("position = [0.0, 0.0] ", 'position = [0.0, "x"] ',
     "[agent]: position[1] must be a number [m], got 'x'"),
    ("facing = 0.0 ", "facing = -inf ",
     "[agent]: facing must be a finite number [deg], got -inf"),
    ("profiles = []", 'profiles = ["weak-waist", "weak-waist"]',
     "[agent]: profiles[1] 'weak-waist' is listed twice"),
    ("profiles = []", 'profiles = "weak-waist"',
     "[agent]: profiles must be a list of profile names, got 'weak-waist'"),
    ('kind = "furniture"', 'knid = "furniture"',
     "object 'table': unknown field 'knid'; did you mean 'kind'?"),
    ("movable = true ", 'movable = "yes" ',
     "object 'block': movable must be true or false, got 'yes'"),
    ("yaw = 0.0 ", "yaw = nan ",
     "object 'table': yaw must be a finite number [deg], got nan"),
    ("position = [1.0, 0.0, 0.0] ", "position = [1.0, 0.0] ",
     "object 'table': position must be a list of 3 numbers [m], got [1.0, 0.0]"),
    ('name = "table"', 'name = "Big table"',
     "object 'Big table': name 'Big table' is not a name of the rule language: start with a "
     "lowercase letter, then letters, digits, '_' or single '-' between words"),
    ('name = "table"\n', "",
     "object #1: name is missing; every object needs a name"),
    ('name = "block"', 'name = "table"',
     "object #2: name 'table' is already used by object #1"),
    ('name = "block"', 'name = "agent"',
     "object #2: name 'agent' is the agent's name"),
    ('  name = "top"', '  name = "top"\n  colour = "red"',
     "object 'table', part 'top': unknown field 'colour'; expected one of 'name', 'box', "
     "'cylinder', 'sphere', 'mesh', 'scale', 'at', 'rpy'"),
    ("{ radius = 0.03, height = 0.71 }   # axis", "{ radus = 0.03, height = 0.71 }   # axis",
     "object 'table', part 'leg1': unknown field 'cylinder.radus'; did you mean "
     "'cylinder.radius'?"),
    ("{ radius = 0.03, height = 0.71 }   # axis", "{ radius = -0.03, height = 0.71 }   # axis",
     "object 'table', part 'leg1': cylinder.radius must be positive, got -0.03"),
    ("{ radius = 0.03, height = 0.71 }   # axis", "{ radius = 0.03 }   # axis",
     "object 'table', part 'leg1': cylinder.height is missing; write e.g. cylinder = { "
     "radius = 0.03, height = 0.71 }"),
    ("{ radius = 0.03, height = 0.71 }   # axis", "[0.03, 0.71]   # axis",
     "object 'table', part 'leg1': cylinder must be a table such as { radius = 0.03, height "
     "= 0.71 }, got [0.03, 0.71]"),
    ("box = [1.2, 0.8, 0.04] ", "box = [1.2, 0.8, 0] ",
     "object 'table', part 'top': box[2] must be positive, got 0"),
    ("box = [1.2, 0.8, 0.04] ", "box = [1.2, 0.8] ",
     "object 'table', part 'top': box must be a list of 3 numbers [m], got [1.2, 0.8]"),
    ("box = [1.2, 0.8, 0.04] ", "sphere = { radius = 0.0 } ",
     "object 'table', part 'top': sphere.radius must be positive, got 0.0"),
    ("at = [0.0, 0.0, 0.73] ", "at = [0.0, inf, 0.73] ",
     "object 'table', part 'top': at[1] must be a finite number [m], got inf"),
    ("at = [0.0, 0.0, 0.73] ", "rpy = [0.0, 0.0] ",
     "object 'table', part 'top': rpy must be a list of 3 numbers [deg], got [0.0, 0.0]"),
    ("  box = [1.2, 0.8, 0.04] ", "  sphere = { radius = 0.1 }\n  box = [1.2, 0.8, 0.04] ",
     "object 'table', part 'top': two shapes (box and sphere); a part has one, make another "
     "part for the other"),
    ("  box = [1.2, 0.8, 0.04] ", "  #",
     "object 'table', part 'top': no shape; give one of box, cylinder, sphere or mesh"),
    ('  name = "top"\n', "",
     "object 'table', part #1: name is missing; every part needs a name"),
    ('name = "leg2"', 'name = "leg1"',
     "object 'table', part #3: name 'leg1' is already used by part #2"),
    ("  box = [0.06, 0.06, 0.06]", "  box = [0.06, 0.06, 0.06]\n  scale = 2",
     "object 'block', part 'body': scale applies to a mesh part only"),
    ("position = [0.0, 0.0] ", "position = [0.3, 0.0] ",
     "[agent]: position [0.3, 0.0] stands inside object 'table': its part 'top' is 0.100 m "
     "from the agent's vertical axis, inside the standing figure's 0.25 m footprint"),
    ("position = [1.0, 0.1, 0.0]", "position = [1.0, 0.1, 0.685]",
     "object 'block', part 'body': interpenetrates object 'table', part 'top' by 35.0 mm; "
     "objects may touch (within 1 mm) but not overlap"),
    ("position = [1.0, 0.1, 0.0]", "position = [1.57, 0.35, 0.0]",
     "object 'block', part 'body': interpenetrates object 'table', part 'leg1' by 40.0 mm; "
     "objects may touch (within 1 mm) but not overlap"),
]
# fmt: on


@pytest.mark.parametrize(("old", "new", "message"), EDITS, ids=[e[1][:30] for e in EDITS])
def test_one_mistake_one_message(tmp_path, old, new, message):
    path = write_task(tmp_path, paper_with(old, new))
    from posplan.solvers.registry import solver_infos

    solvers = ", ".join(info.name for info in solver_infos())
    expected = message.replace("{folder}", str(tmp_path)).replace("{solvers}", solvers)
    assert str(error_of(path)) == f"{path}: {expected}"


def test_unknown_top_level_table(tmp_path):
    path = write_task(tmp_path, PAPER + '\n[objects]\nname = "x"\n')
    assert str(error_of(path)) == f"{path}: unknown table 'objects'; did you mean 'object'?"


def test_object_written_as_a_single_table(tmp_path):
    path = write_task(tmp_path, '[task]\ngoal = "a"\n[object]\nname = "x"\n')
    assert str(error_of(path)) == f"{path}: object must be an array of tables: write " \
        "[[object]], not [object]"  # fmt: skip


def test_object_without_parts(tmp_path):
    path = write_task(tmp_path, '[task]\ngoal = "a"\n[[object]]\nname = "x"\n')
    assert str(error_of(path)) == f"{path}: object 'x': has no parts; add [[object.part]] entries"


# -- mesh files -----------------------------------------------------------------------------


def mesh_task(folder: Path, file: str) -> Path:
    return write_task(
        folder,
        f"""
[task]
goal = "reach(agent, crate)"
[[object]]
name = "crate"
position = [2.0, 0.0, 0.0]
  [[object.part]]
  name = "body"
  mesh = "{file}"
""",
    )


def test_mesh_trimesh_cannot_read(tmp_path):
    (tmp_path / "crate.glb").write_bytes(b"xxxx")
    path = mesh_task(tmp_path, "crate.glb")
    error = error_of(path)
    assert str(error) == f"{path}: object 'crate', part 'body': mesh 'crate.glb' cannot be read " \
        "by trimesh: incorrect header on GLB file"  # fmt: skip
    assert error.__cause__ is not None  # the translated trimesh exception rides along


def test_mesh_format_trimesh_does_not_know(tmp_path):
    (tmp_path / "crate.foo").write_text("1 2 3\n")
    message = str(error_of(mesh_task(tmp_path, "crate.foo")))
    assert message.endswith(
        "object 'crate', part 'body': mesh 'crate.foo': trimesh reads no '.foo' files; it reads "
        + ", ".join("." + f for f in sorted(trimesh.available_formats()))
    )
    assert ".obj" in message and ".stl" in message


def test_mesh_without_triangles(tmp_path):
    (tmp_path / "crate.obj").write_text("# nothing but a comment\nv 0 0 0\n")
    path = mesh_task(tmp_path, "crate.obj")
    assert str(error_of(path)) == f"{path}: object 'crate', part 'body': mesh 'crate.obj' holds " \
        "no triangles"  # fmt: skip


def test_mesh_that_is_a_folder(tmp_path):
    (tmp_path / "crate.obj").mkdir()
    path = mesh_task(tmp_path, "crate.obj")
    assert str(error_of(path)) == f"{path}: object 'crate', part 'body': mesh file 'crate.obj' " \
        f"is a folder (looked for {tmp_path / 'crate.obj'})"  # fmt: skip


def test_mesh_scale_must_be_positive(tmp_path):
    trimesh.creation.box().export(tmp_path / "crate.stl")
    text = mesh_task(tmp_path, "crate.stl").read_text() + "  scale = [1, -1, 1]\n"
    path = write_task(tmp_path, text)
    assert str(error_of(path)) == f"{path}: object 'crate', part 'body': scale[1] must be " \
        "positive, got -1"  # fmt: skip
