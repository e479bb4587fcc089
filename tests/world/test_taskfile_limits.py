"""Task files whose values are out of any sane range, files that are not files, and paths that
leave the allowed folders: one message naming the file and the field, never a traceback.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from helpers.tasks import PAPER, TASKS, error_of, paper_with, write_task

from posplan.cli.main import main
from posplan.world.taskfile import load_task

HUGE = "1" + "0" * 400  # a 401-digit integer: float() of it overflows

EDITS = [
    (
        "stature = 1.75 ",
        f"stature = {HUGE} ",
        "[agent]: stature must be a finite number [m], got an integer of about 401 digits",
    ),
    (
        "mass = 75.0 ",
        f"mass = -{HUGE} ",
        "[agent]: mass must be a finite number [kg], got an integer of about 401 digits",
    ),
    (
        "position = [0.0, 0.0] ",
        f"position = [{HUGE}, 0.0] ",
        "[agent]: position[0] must be a finite number [m], got an integer of about 401 digits",
    ),
    (
        "position = [0.0, 0.0] ",
        "position = [1e200, 0.0] ",
        "[agent]: position[0] must be within ±1000 m, got 1e+200",
    ),
    ("facing = 0.0 ", "facing = 1e308 ", "[agent]: facing must be within ±360 deg, got 1e+308"),
    (
        "position = [1.0, 0.0, 0.0] ",
        "position = [1.0, 1e308, 0.0] ",
        "object 'table': position[1] must be within ±1000 m, got 1e+308",
    ),
    ("yaw = 0.0 ", "yaw = -1e200 ", "object 'table': yaw must be within ±360 deg, got -1e+200"),
    (
        "box = [1.2, 0.8, 0.04] ",
        "box = [1e200, 0.8, 0.04] ",
        "object 'table', part 'top': box[0] must be between 0.001 and 100 m, got 1e+200",
    ),
    (
        "box = [1.2, 0.8, 0.04] ",
        "box = [1.2, 0.8, 0.0001] ",
        "object 'table', part 'top': box[2] must be between 0.001 and 100 m, got 0.0001",
    ),
    (
        "{ radius = 0.03, height = 0.71 }   # axis",
        "{ radius = 0.03, height = 1e308 }   # axis",
        "object 'table', part 'leg1': cylinder.height must be between 0.001 and 100 m, got 1e+308",
    ),
    (
        "at = [0.0, 0.0, 0.73] ",
        "at = [0.0, 0.0, 1e200] ",
        "object 'table', part 'top': at[2] must be within ±1000 m, got 1e+200",
    ),
    (
        "at = [0.0, 0.0, 0.73] ",
        "at = [0.0, 0.0, 999.99] ",
        "object 'table', part 'top': reaches 1000.01 m from the origin; the scene must lie within "
        "±1000 m on every axis",
    ),
    (
        "at = [0.0, 0.0, 0.73] ",
        "rpy = [0.0, 0.0, 1e200] ",
        "object 'table', part 'top': rpy[2] must be within ±360 deg, got 1e+200",
    ),
    (
        'rules = ["paper_table.rules"]',
        "seed = 4294967296",
        "[task]: seed must be at most 4294967295, got 4294967296",
    ),
    (
        'rules = ["paper_table.rules"]',
        'rules = ["/etc/hostname"]',
        "[task]: rules[0] '/etc/hostname' is outside the task's folder and the search path; "
        "pass its folder with --path /etc to allow it",
    ),
]


@pytest.mark.parametrize(("old", "new", "message"), EDITS, ids=[e[1][:30] for e in EDITS])
def test_out_of_range_value_is_named(tmp_path, old, new, message):
    path = write_task(tmp_path, paper_with(old, new))
    assert str(error_of(path)) == f"{path}: {message}"


def test_a_huge_box_around_the_agent_is_caught(tmp_path):
    # 1e200 m is refused by its range; the largest box allowed still encloses the agent.
    path = write_task(tmp_path, paper_with("box = [0.06, 0.06, 0.06]", "box = [100, 100, 100]"))
    path.write_text(path.read_text().replace("position = [1.0, 0.1, 0.0]", "position = [0, 0, 0]"))
    error = error_of(path)
    assert (error.entry, error.field) == ("[agent]", "position")
    assert "stands inside object 'block'" in str(error)


def test_an_integer_past_pythons_digit_cap(tmp_path):
    path = write_task(tmp_path, paper_with("stature = 1.75 ", "stature = " + "9" * 5000 + " "))
    assert str(error_of(path)) == (
        f"{path}: a number has more than 4,300 digits; numbers here are metres, degrees, kg"
    )


def test_rules_outside_the_folder_need_path(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / "paper_table.rules").write_text((TASKS / "paper_table.rules").read_text())
    task_dir = tmp_path / "task"
    task_dir.mkdir()
    text = paper_with('rules = ["paper_table.rules"]', 'rules = ["../shared/paper_table.rules"]')
    path = write_task(task_dir, text)
    error = error_of(path)
    assert (error.entry, error.field) == ("[task]", "rules[0]")
    assert str(error).endswith(f"pass its folder with --path {shared} to allow it")
    task = load_task(path, search_path=[shared])
    assert task.rules == ((shared / "paper_table.rules").resolve(),)


def test_rules_in_a_subfolder_are_inside(tmp_path):
    (tmp_path / "rules").mkdir()
    (tmp_path / "rules" / "paper_table.rules").write_text((TASKS / "paper_table.rules").read_text())
    text = paper_with('rules = ["paper_table.rules"]', 'rules = ["rules/paper_table.rules"]')
    assert load_task(write_task(tmp_path, text)).rules


def test_task_file_larger_than_its_cap(tmp_path, monkeypatch):
    monkeypatch.setenv("POSPLAN_MAX_TASK_MB", "0.001")
    path = write_task(tmp_path, PAPER + "#" * 2000 + "\n")
    assert str(error_of(path)) == (
        f"{path}: the task file is larger than 0.0 MB; set POSPLAN_MAX_TASK_MB (in MB) to "
        "raise the limit"
    )


def test_task_file_that_is_a_fifo(tmp_path):
    os.mkfifo(tmp_path / "task.toml")
    assert str(error_of(tmp_path / "task.toml")) == (
        f"{tmp_path / 'task.toml'}: not a regular file; give the path of a task file"
    )


@pytest.mark.parametrize("command", ["scene", "plan"])
def test_dev_zero_fails_at_once_with_one_message(command, capsys, tmp_path):
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero here")
    code = main([command, "/dev/zero", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.strip() == "error: /dev/zero: not a regular file; give the path of a task file"


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("a\\u0000b", "rules[0] 'a\\x00b' holds a NUL character"),
        (
            "x" * 5000,
            "rules[0] 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx'... "
            "(5000 characters): File name too long",
        ),
    ],
    ids=["nul", "too-long"],
)
def test_file_names_the_system_refuses(tmp_path, name, message):
    path = write_task(tmp_path, paper_with('rules = ["paper_table.rules"]', f'rules = ["{name}"]'))
    assert str(error_of(path)) == f"{path}: [task]: {message}"


def test_mesh_name_that_loops(tmp_path):
    (tmp_path / "a.obj").symlink_to(tmp_path / "b.obj")
    (tmp_path / "b.obj").symlink_to(tmp_path / "a.obj")
    text = PAPER.replace("box = [0.06, 0.06, 0.06]", 'mesh = "a.obj"', 1)
    path = write_task(tmp_path, text)
    assert str(error_of(path)) == (
        f"{path}: object 'block', part 'body': mesh 'a.obj': Too many levels of symbolic links"
    )
