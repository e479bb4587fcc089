"""Task files: every mistake gets one message naming the file, the entry and the field
(the good files are in ``test_taskfile.py``).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import trimesh
from helpers.tasks import PAPER, TASKS, error_of, paper_with, write_task

from posplan.errors import PosplanError
from posplan.solvers.registry import solver_infos
from posplan.world.taskfile import load_task
from posplan.world.validation import TaskError

#: The backends installed here, as the command line passes them to :func:`load_task`.
SOLVERS = tuple(info.name for info in solver_infos())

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

EDITS = [
    # (text in paper_table.toml, replacement, the message after "task.toml: ")
    (
        'goal = "pick-up(agent, block)"',
        "rules2 = []",
        "[task]: unknown field 'rules2'; did you mean 'rules'?",
    ),
    (
        'goal = "pick-up(agent, block)" ',
        "",
        "[task]: goal is missing; write the task's goal in the rule language, e.g. goal = "
        '"pick-up(agent, block)"',
    ),
    (
        'goal = "pick-up(agent, block)"',
        'goal = "  "',
        '[task]: goal is empty; write e.g. goal = "pick-up(agent, block)"',
    ),
    ('goal = "pick-up(agent, block)"', "goal = 3", "[task]: goal must be a string, got 3"),
    (
        'goal = "pick-up(agent, block)"',
        'goal = "p(X) :- q(X)"',
        "[task]: goal 'p(X) :- q(X)' does not parse: at 1:1: a goal is one term, not a rule",
    ),
    (
        'rules = ["paper_table.rules"]',
        'rules = ["nope.rules"]',
        "[task]: rules[0] 'nope.rules': no such file (looked for {folder}/nope.rules)",
    ),
    (
        'rules = ["paper_table.rules"]',
        'rules = "paper_table.rules"',
        "[task]: rules must be a list of file names, got 'paper_table.rules'",
    ),
    (
        'rules = ["paper_table.rules"]',
        'solver = "scipy_ik"',
        "[task]: unknown solver 'scipy_ik'; did you mean 'scipy-ik'? (`posplan solvers` lists "
        "them: {solvers})",
    ),
    (
        'rules = ["paper_table.rules"]',
        "seed = -1",
        "[task]: seed must be a non-negative integer, got -1",
    ),
    (
        'rules = ["paper_table.rules"]',
        "seed = true",
        "[task]: seed must be a non-negative integer, got true",
    ),
    ("stature = 1.75", "statur = 1.75", "[agent]: unknown field 'statur'; did you mean 'stature'?"),
    ("mass = 75.0 ", 'mass = "heavy" ', "[agent]: mass must be a number [kg], got 'heavy'"),
    ("stature = 1.75 ", "stature = nan ", "[agent]: stature: expected a finite number, got nan"),
    (
        "stature = 1.75 ",
        "stature = 3 ",
        "[agent]: stature: expected metres between 0.5 and 2.6, got 3",
    ),
    ("mass = 75.0 ", "mass = 5.0 ", "[agent]: mass: expected kilograms between 10 and 400, got 5"),
    ('sex = "male"', 'sex = "m"', "[agent]: sex: expected 'male' or 'female', got 'm'"),
    (
        'sex = "male"',
        "percentile = 100",
        "[agent]: percentile: expected a value between 0 and 100, got 100",
    ),
    (
        'name = "agent"',
        'name = "Agent"',
        "[agent]: name 'Agent' is not a name of the rule language: start with a lowercase "
        "letter, then letters, digits, '_' or single '-' between words",
    ),
    (
        "position = [0.0, 0.0] ",
        "position = [0.0, 0.0, 0.0] ",
        "[agent]: position must be a list of 2 numbers [m], got [0.0, 0.0, 0.0]",
    ),
    (
        "position = [0.0, 0.0] ",
        'position = [0.0, "x"] ',
        "[agent]: position[1] must be a number [m], got 'x'",
    ),
    ("facing = 0.0 ", "facing = -inf ", "[agent]: facing must be a finite number [deg], got -inf"),
    (
        "profiles = []",
        'profiles = ["weak-waist", "weak-waist"]',
        "[agent]: profiles[1] 'weak-waist' is listed twice",
    ),
    (
        "profiles = []",
        'profiles = "weak-waist"',
        "[agent]: profiles must be a list of profile names, got 'weak-waist'",
    ),
    (
        'kind = "furniture"',
        'knid = "furniture"',
        "object 'table': unknown field 'knid'; did you mean 'kind'?",
    ),
    (
        "movable = true ",
        'movable = "yes" ',
        "object 'block': movable must be true or false, got 'yes'",
    ),
    ("yaw = 0.0 ", "yaw = nan ", "object 'table': yaw must be a finite number [deg], got nan"),
    (
        "position = [1.0, 0.0, 0.0] ",
        "position = [1.0, 0.0] ",
        "object 'table': position must be a list of 3 numbers [m], got [1.0, 0.0]",
    ),
    (
        'name = "table"',
        'name = "Big table"',
        "object 'Big table': name 'Big table' is not a name of the rule language: start with a "
        "lowercase letter, then letters, digits, '_' or single '-' between words",
    ),
    ('name = "table"\n', "", "object #1: name is missing; every object needs a name"),
    ('name = "block"', 'name = "table"', "object #2: name 'table' is already used by object #1"),
    ('name = "block"', 'name = "agent"', "object #2: name 'agent' is the agent's name"),
    (
        '  name = "top"',
        '  name = "top"\n  colour = "red"',
        "object 'table', part 'top': unknown field 'colour'; expected one of 'name', 'box', "
        "'cylinder', 'sphere', 'mesh', 'scale', 'at', 'rpy'",
    ),
    (
        "{ radius = 0.03, height = 0.71 }   # axis",
        "{ radus = 0.03, height = 0.71 }   # axis",
        "object 'table', part 'leg1': unknown field 'cylinder.radus'; did you mean "
        "'cylinder.radius'?",
    ),
    (
        "{ radius = 0.03, height = 0.71 }   # axis",
        "{ radius = -0.03, height = 0.71 }   # axis",
        "object 'table', part 'leg1': cylinder.radius must be positive, got -0.03",
    ),
    (
        "{ radius = 0.03, height = 0.71 }   # axis",
        "{ radius = 0.03 }   # axis",
        "object 'table', part 'leg1': cylinder.height is missing; write e.g. cylinder = { "
        "radius = 0.03, height = 0.71 }",
    ),
    (
        "{ radius = 0.03, height = 0.71 }   # axis",
        "[0.03, 0.71]   # axis",
        "object 'table', part 'leg1': cylinder must be a table such as { radius = 0.03, height "
        "= 0.71 }, got [0.03, 0.71]",
    ),
    (
        "box = [1.2, 0.8, 0.04] ",
        "box = [1.2, 0.8, 0] ",
        "object 'table', part 'top': box[2] must be positive, got 0",
    ),
    (
        "box = [1.2, 0.8, 0.04] ",
        "box = [1.2, 0.8] ",
        "object 'table', part 'top': box must be a list of 3 numbers [m], got [1.2, 0.8]",
    ),
    (
        "box = [1.2, 0.8, 0.04] ",
        "sphere = { radius = 0.0 } ",
        "object 'table', part 'top': sphere.radius must be positive, got 0.0",
    ),
    (
        "at = [0.0, 0.0, 0.73] ",
        "at = [0.0, inf, 0.73] ",
        "object 'table', part 'top': at[1] must be a finite number [m], got inf",
    ),
    (
        "at = [0.0, 0.0, 0.73] ",
        "rpy = [0.0, 0.0] ",
        "object 'table', part 'top': rpy must be a list of 3 numbers [deg], got [0.0, 0.0]",
    ),
    (
        "  box = [1.2, 0.8, 0.04] ",
        "  sphere = { radius = 0.1 }\n  box = [1.2, 0.8, 0.04] ",
        "object 'table', part 'top': two shapes (box and sphere); a part has one, make another "
        "part for the other",
    ),
    (
        "  box = [1.2, 0.8, 0.04] ",
        "  #",
        "object 'table', part 'top': no shape; give one of box, cylinder, sphere or mesh",
    ),
    ('  name = "top"\n', "", "object 'table', part #1: name is missing; every part needs a name"),
    (
        'name = "leg2"',
        'name = "leg1"',
        "object 'table', part #3: name 'leg1' is already used by part #2",
    ),
    (
        "  box = [0.06, 0.06, 0.06]",
        "  box = [0.06, 0.06, 0.06]\n  scale = 2",
        "object 'block', part 'body': scale applies to a mesh part only",
    ),
    (
        "position = [0.0, 0.0] ",
        "position = [0.3, 0.0] ",
        "[agent]: position [0.3, 0.0] stands inside object 'table': its part 'top' is 0.100 m "
        "from the agent's vertical axis, inside the standing figure's 0.25 m footprint",
    ),
    (
        "position = [1.0, 0.1, 0.0]",
        "position = [1.0, 0.1, 0.685]",
        "object 'block', part 'body': interpenetrates object 'table', part 'top' by 35.0 mm; "
        "objects may touch (within 1 mm) but not overlap",
    ),
    (
        "position = [1.0, 0.1, 0.0]",
        "position = [1.57, 0.35, 0.0]",
        "object 'block', part 'body': interpenetrates object 'table', part 'leg1' by 40.0 mm; "
        "objects may touch (within 1 mm) but not overlap",
    ),
]


@pytest.mark.parametrize(("old", "new", "message"), EDITS, ids=[e[1][:30] for e in EDITS])
def test_one_mistake_one_message(tmp_path, old, new, message):
    path = write_task(tmp_path, paper_with(old, new))
    expected = message.replace("{folder}", str(tmp_path)).replace("{solvers}", ", ".join(SOLVERS))
    with pytest.raises(TaskError) as info:
        load_task(path, solvers=SOLVERS)
    assert str(info.value) == f"{path}: {expected}"


def test_a_solver_is_checked_against_the_names_the_caller_passes(tmp_path):
    # The world does not know the backends: the caller that plans passes their names.
    path = write_task(tmp_path, paper_with('rules = ["paper_table.rules"]', 'solver = "mine"'))
    assert load_task(path).solver == "mine"
    assert load_task(path, solvers=("mine",)).solver == "mine"
    with pytest.raises(TaskError) as info:
        load_task(path, solvers=("scipy-ik", "casadi-nlp"))
    assert (info.value.entry, info.value.field) == ("[task]", "solver")
    assert "unknown solver 'mine'" in str(info.value)
    assert "lists them: scipy-ik, casadi-nlp)" in str(info.value)


def test_unknown_top_level_table(tmp_path):
    path = write_task(tmp_path, PAPER + '\n[objects]\nname = "x"\n')
    assert str(error_of(path)) == f"{path}: unknown table 'objects'; did you mean 'object'?"


def test_object_written_as_a_single_table(tmp_path):
    path = write_task(tmp_path, '[task]\ngoal = "a"\n[object]\nname = "x"\n')
    assert (
        str(error_of(path)) == f"{path}: object must be an array of tables: write "
        "[[object]], not [object]"
    )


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
    assert (
        str(error) == f"{path}: object 'crate', part 'body': mesh 'crate.glb' cannot be read "
        "by trimesh: incorrect header on GLB file"
    )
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
    assert (
        str(error_of(path)) == f"{path}: object 'crate', part 'body': mesh 'crate.obj' holds "
        "no triangles"
    )


def test_mesh_that_is_a_folder(tmp_path):
    (tmp_path / "crate.obj").mkdir()
    path = mesh_task(tmp_path, "crate.obj")
    assert (
        str(error_of(path)) == f"{path}: object 'crate', part 'body': mesh file 'crate.obj' "
        f"is a folder (looked for {tmp_path / 'crate.obj'})"
    )


def test_mesh_scale_must_be_positive(tmp_path):
    trimesh.creation.box().export(tmp_path / "crate.stl")
    text = mesh_task(tmp_path, "crate.stl").read_text() + "  scale = [1, -1, 1]\n"
    path = write_task(tmp_path, text)
    assert (
        str(error_of(path)) == f"{path}: object 'crate', part 'body': scale[1] must be "
        "positive, got -1"
    )
