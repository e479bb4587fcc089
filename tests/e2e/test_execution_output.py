"""``posplan plan`` executes the plan (paper §3.1, the execution process): ``plan.json``'s
``execution`` block, valid against the schema, a frame every 1/fps seconds from 0 to the
duration, the key postures frames of that motion, the exit code and the one line said when
the execution stops, ``--no-execute``, ``--fps`` and the execution budgets (DESIGN.md §10).
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from posplan.cli.main import main
from posplan.motion.executed import FRAME_POINTS
from posplan.schemas import plan_schema

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FLOOR = EXAMPLES / "floor_object" / "task.toml"
VALIDATOR = jsonschema.Draft202012Validator(plan_schema())


def _plan(out: Path, *options: str) -> tuple[int, dict]:
    code = main(["plan", str(FLOOR), "--out", str(out), "--quiet", *options])
    return code, json.loads((out / "plan.json").read_text())


@pytest.fixture(scope="module")
def executed(tmp_path_factory) -> dict:
    """The floor example planned and executed once, at the default 30 frames a second:
    the exit code, what was printed and plan.json.
    """
    out = tmp_path_factory.mktemp("executed") / "out"
    # capsys is for one test only: this module-wide run captures its output by hand.
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["plan", str(FLOOR), "--out", str(out), "--quiet"])
    doc = json.loads((out / "plan.json").read_text())
    return {"code": code, "stdout": stdout.getvalue(), "stderr": stderr.getvalue(), "doc": doc}


@pytest.fixture(scope="module")
def planned_only(tmp_path_factory) -> dict:
    """The same plan with ``--no-execute``."""
    code, doc = _plan(tmp_path_factory.mktemp("planned") / "out", "--no-execute")
    assert code == 0
    return doc


def test_the_document_has_an_execution_block_valid_against_the_schema(executed):
    doc = executed["doc"]
    VALIDATOR.validate(doc)
    assert doc["status"] == "success"  # the plan stands, whatever the execution gave
    execution = doc["execution"]
    assert execution["fps"] == 30 and execution["status"] in ("complete", "stopped")
    assert (execution["reason"] is None) == (execution["status"] == "complete")
    stats = doc["stats"]
    assert stats["frames"] == len(execution["frames"]) and stats["cycles"] == len(
        execution["cycles"]
    )
    assert stats["execution_seconds"] == pytest.approx(execution["compute_seconds"], abs=1e-3)


def test_a_frame_every_thirtieth_of_a_second_from_0_to_the_duration(executed):
    execution = executed["doc"]["execution"]
    times = np.array([f["time"] for f in execution["frames"]])
    assert times[0] == 0.0 and times[-1] == pytest.approx(execution["duration"], abs=1e-6)
    steps = np.diff(times)
    # Every step is 1/30 s (to the 1 µs the times are written to); the last may be shorter,
    # where the chart ends between two frames.
    assert np.allclose(steps[:-1], 1 / 30, atol=2e-6)
    assert 0 < steps[-1] <= 1 / 30 + 2e-6
    if execution["status"] == "complete":
        end = max(m["end"] for m in execution["chart"])
        assert execution["duration"] == pytest.approx(end, abs=1e-4)


def test_every_frame_has_the_figures_posture_points_support_and_clearance(executed):
    params = set(executed["doc"]["keyframes"][0]["posture"])  # every posture parameter
    assert len(params) > 40
    chart = executed["doc"]["execution"]["chart"]
    for frame in executed["doc"]["execution"]["frames"]:
        assert set(frame["posture"]) == params
        assert set(frame["points"]) == {*FRAME_POINTS, "com"}
        assert frame["support"] in ("both", "left", "right")
        assert all(0 <= i < len(chart) for i in frame["motions"])
    # The first frame is the agent as it stands: both feet down, nothing running.
    first = executed["doc"]["execution"]["frames"][0]
    assert first["support"] == "both" and first["motions"] == [] and first["held"] is None
    assert first["balance"] > 0


def test_the_executed_chart_runs_the_planned_motions(executed):
    doc = executed["doc"]
    motions, chart = doc["motions"], doc["execution"]["chart"]
    planned = [m for m in chart if m["origin"] == "planned"]
    # Every planned motion is in the executed chart once, as planned (its action), maybe later.
    assert sorted(m["planned"] for m in planned) == list(range(len(motions)))
    for m in planned:
        assert m["action"] == motions[m["planned"]]["action"]
        assert m["primitive"] == motions[m["planned"]]["primitive"]
    assert all(m["origin"] == "replanned" for m in chart if m not in planned)


def test_the_key_postures_are_frames_of_the_executed_motion(executed):
    doc = executed["doc"]
    frames, keys = doc["execution"]["frames"], doc["keyframes"]
    assert keys[0]["frame"] == 0 and keys[0]["time"] == 0.0
    for key in keys:
        if "frame" not in key:
            # Only a key posture the motion never reached (it stopped before) stays planned:
            # at its planned time, which replanning's delays may have put before the stop.
            assert doc["execution"]["status"] == "stopped"
            continue
        frame = frames[key["frame"]]
        assert key["time"] == pytest.approx(frame["time"], abs=1e-6)
        assert key["posture"] == pytest.approx(frame["posture"], abs=1e-6)
        assert set(key["points"]) == set(frame["points"])
        for name, point in frame["points"].items():
            assert key["points"][name] == pytest.approx(point, abs=1e-4), name
    if doc["execution"]["status"] == "complete":
        assert all("frame" in k for k in keys)
        # The last key posture ends the hand's move to the parcel: the executed end of the
        # planned move of the right hand (the last entry running it).
        reach = next(i for i, m in enumerate(doc["motions"]) if m["part"] == "agent.right_hand")
        end = max(m["end"] for m in doc["execution"]["chart"] if m["planned"] == reach)
        assert keys[-1]["time"] == pytest.approx(end, abs=0.5 / 30)


def test_the_exit_code_and_the_line_said_follow_the_execution(executed):
    execution = executed["doc"]["execution"]
    stdout, stderr = executed["stdout"], executed["stderr"]
    if execution["status"] == "complete":
        assert executed["code"] == 0 and stderr == ""
        assert "\nexecuted: " in stdout
        return
    # Plan found, motion stopped: exit 0 (a plan exists), the reason on standard error as
    # one warning line (even with --quiet), and the summary says it too.
    assert executed["code"] == 0
    assert stderr.splitlines() == [f"warning: execution stopped: {execution['reason']}"]
    assert "\nexecution stopped (" in stdout


def test_the_summary_gives_frames_motion_and_compute_seconds_and_cycles(executed):
    execution = executed["doc"]["execution"]
    line = next(s for s in executed["stdout"].splitlines() if s.startswith("execut"))
    n = len(execution["frames"])
    assert f"{n} frames at 30 a second, {execution['duration']:.2f} s of motion" in line
    # The line rounds the seconds to a hundredth, the document to a thousandth: the two
    # agree within what the rounding leaves (1.475 may be written 1.47 or 1.48).
    shown = float(re.search(r"computed in ([0-9.]+) s", line)[1])
    assert abs(shown - execution["compute_seconds"]) <= 0.0051
    assert f"{len(execution['cycles'])} replanning cycle" in line


def test_no_execute_keeps_the_plan_alone(executed, planned_only, tmp_path, capsys):
    VALIDATOR.validate(planned_only)
    assert planned_only["execution"] is None
    assert not {"frames", "cycles", "execution_seconds"} & set(planned_only["stats"])
    # The key postures as planned: the start and the placement at the end of the reach.
    assert [k["time"] for k in planned_only["keyframes"]] == [0.0, 2.6]
    assert not any("frame" in k for k in planned_only["keyframes"])
    # The same plan either way: its motions do not depend on the execution.
    assert planned_only["motions"] == executed["doc"]["motions"]
    assert planned_only["goal_tree"] == executed["doc"]["goal_tree"]


def test_no_execute_prints_no_execution_line(tmp_path, capsys):
    assert main(["plan", str(FLOOR), "--out", str(tmp_path / "p"), "--no-execute"]) == 0
    stdout, stderr = capsys.readouterr()
    assert "\nexecut" not in stdout and "executing" not in stderr
    assert "keyframe-1.png  t = 2.6 s  right_hand bend\n" in stdout


@pytest.mark.parametrize("fps", ["0", "abc", "1000", "-5", "nan", "inf", "240.5"])
@pytest.mark.parametrize("command", ["plan", "demo"])
def test_a_bad_fps_is_one_line_exit_2_before_anything_runs(tmp_path, capsys, fps, command):
    task = [str(FLOOR)] if command == "plan" else []
    assert main([command, *task, "--out", str(tmp_path / "p"), "--fps", fps]) == 2
    stdout, stderr = capsys.readouterr()
    assert stdout == ""
    assert stderr.splitlines() == [
        f"error: --fps {fps}: expected frames a second, a number more than 0 and at most 240"
    ]
    assert list(tmp_path.iterdir()) == []  # nothing planned, nothing written


@pytest.mark.parametrize(
    ("variable", "value"),
    [("POSPLAN_EXECUTE_FRAMES", "0"), ("POSPLAN_EXECUTE_SECONDS", "abc")],
)
def test_a_bad_execution_budget_is_named_exit_2(tmp_path, capsys, monkeypatch, variable, value):
    monkeypatch.setenv(variable, value)
    assert main(["plan", str(FLOOR), "--out", str(tmp_path / "p"), "--quiet"]) == 2
    _, stderr = capsys.readouterr()
    assert len(stderr.splitlines()) == 1
    assert stderr.startswith(f"error: {variable}={value}: must be a positive ")
    assert list(tmp_path.iterdir()) == []


def test_a_spent_execution_budget_stops_the_motion_not_the_plan(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("POSPLAN_EXECUTE_FRAMES", "3")
    out = tmp_path / "p"
    code, doc = _plan(out, "--fps", "15")
    _, stderr = capsys.readouterr()
    VALIDATOR.validate(doc)
    assert code == 0 and doc["status"] == "success"
    execution = doc["execution"]
    assert execution["status"] == "stopped" and execution["fps"] == 15
    assert "budget" in execution["reason"]
    assert stderr.splitlines() == [f"warning: execution stopped: {execution['reason']}"]
    # The frames up to the budget, 1/15 s apart; the key postures after them as planned,
    # their pictures drawn all the same.
    times = [f["time"] for f in execution["frames"]]
    assert times == pytest.approx([0.0, 1 / 15, 2 / 15, 3 / 15], abs=1e-6)  # 3 after the start
    assert [("frame" in k) for k in doc["keyframes"]] == [True, False]
    assert (out / "keyframe-1.png").stat().st_size > 0


def test_a_plan_with_no_motions_executes_as_one_frame(tmp_path, capsys):
    task = tmp_path / "look.toml"
    task.write_text(
        FLOOR.read_text().replace('"pick-up(agent, parcel)"', '"look-at(agent, parcel)"')
    )
    out = tmp_path / "p"
    assert main(["plan", str(task), "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "plan.json").read_text())
    VALIDATOR.validate(doc)
    execution = doc["execution"]
    assert execution["status"] == "complete" and execution["duration"] == 0.0
    assert len(execution["frames"]) == 1 and execution["chart"] == []
    assert doc["keyframes"][0]["frame"] == 0


@pytest.mark.slow
def test_the_same_task_and_seed_give_the_same_motion(executed, tmp_path, capsys):
    code, again = _plan(tmp_path / "again")
    assert code == executed["code"]
    first = copy.deepcopy(executed["doc"]["execution"])
    second = again["execution"]
    for doc in (first, second):
        doc.pop("compute_seconds")
        for cycle in doc["cycles"]:
            cycle.pop("seconds")
    assert second == first
    assert again["keyframes"] == executed["doc"]["keyframes"]


#: A cube on a counter within reach from where the agent stands: no step, a turn, the reach,
#: the grasp and the lift (an execution that runs whole).
COUNTER = """
[task]
goal = "pick-up(agent, cube)"
description = "pick up a cube on a counter within reach"

[agent]
name = "agent"
sex = "male"
stature = 1.75
mass = 75.0
position = [0.0, 0.0]
facing = 0.0
profiles = []

[[object]]
name = "counter"
kind = "box"
movable = false
position = [0.55, -0.2, 0.0]
  [[object.part]]
  name = "top"
  box = [0.3, 0.4, 0.9]
  at = [0.0, 0.0, 0.45]

[[object]]
name = "cube"
kind = "box"
movable = true
position = [0.45, -0.2, 0.9]
  [[object.part]]
  name = "body"
  box = [0.06, 0.06, 0.06]
  at = [0.0, 0.0, 0.03]
"""


@pytest.mark.slow
def test_a_reach_executed_whole_exits_0_with_every_key_posture_a_frame(tmp_path, capsys):
    task = tmp_path / "counter.toml"
    task.write_text(COUNTER)
    out = tmp_path / "out"
    assert main(["plan", str(task), "--out", str(out), "--quiet"]) == 0
    stdout, stderr = capsys.readouterr()
    doc = json.loads((out / "plan.json").read_text())
    VALIDATOR.validate(doc)
    execution = doc["execution"]
    assert stderr == "" and execution["status"] == "complete" and execution["reason"] is None
    assert f"\nexecuted: {len(execution['frames'])} frames at 30 a second, " in stdout
    frames, keys = execution["frames"], doc["keyframes"]
    assert [k.get("frame") is not None for k in keys] == [True] * len(keys)
    # The reach's key posture is the frame at the executed end of the hand's move.
    reach = next(i for i, m in enumerate(doc["motions"]) if m["part"] == "agent.right_hand")
    end = max(m["end"] for m in execution["chart"] if m["planned"] == reach)
    assert keys[-1]["time"] == pytest.approx(end, abs=0.5 / 30)
    assert keys[-1]["posture"] == pytest.approx(frames[keys[-1]["frame"]]["posture"], abs=1e-6)
    # The cube rides with the hand from the grasp's end on, and is lifted off the counter.
    grasp = next(m for m in execution["chart"] if m["primitive"] == "grasp")
    held = [f for f in frames if f["held"] is not None]
    assert held and held[0]["time"] >= grasp["end"] - 1 / 30
    assert held[-1]["held"]["object"] == "cube" and held[-1]["held"]["position"][2] > 0.93
