"""``posplan plan``'s output folder: only posplan's own files replaced or removed (the
manifest), every check before any change, staging inside the folder, reproducible files,
and the options and numbers a person reads (DESIGN.md §10–11)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from posplan import __version__
from posplan.cli.main import main
from posplan.cli.output_folder import MANIFEST, STAGING_PREFIX
from posplan.motion.chart import NO_MOTION
from posplan.solvers.discrete import search as placement_search

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FLOOR = EXAMPLES / "floor_object" / "task.toml"
OUT_OF_REACH = EXAMPLES / "shelf" / "out_of_reach.toml"
PLAN_FILES = ["chart.png", "chart.svg", "keyframe-0.png", "keyframe-1.png", "plan.json"]


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def no_staging_left(*folders: Path) -> bool:
    return not any(p.name.startswith(STAGING_PREFIX) for f in folders for p in f.iterdir())


def test_user_files_with_posplan_like_names_survive_reruns_in_the_current_folder(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    mine = {"keyframe-notes.txt": "notes", "keyframe-9.png.bak": "old", "chart.png.orig": "x"}
    for name, text in mine.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "keyframe-drafts").mkdir()
    (tmp_path / "keyframe-drafts" / "keyframe-0.png").write_text("draft")
    assert main(["plan", str(FLOOR), "--out", ".", "--quiet", "--no-execute"]) == 0
    assert set(PLAN_FILES) <= set(listing(tmp_path))
    # A rerun that fails writes only plan.json: posplan's chart and key postures go, the
    # user's files stay, whatever their names.
    assert main(["plan", str(OUT_OF_REACH), "--out", ".", "--quiet"]) == 1
    assert listing(tmp_path) == sorted([MANIFEST, "keyframe-drafts", "plan.json", *mine])
    assert {n: (tmp_path / n).read_text() for n in mine} == mine
    assert (tmp_path / "keyframe-drafts" / "keyframe-0.png").read_text() == "draft"


def test_a_rerun_into_a_folder_with_a_keyframe_folder_succeeds(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "keyframe-drafts").mkdir(parents=True)
    (out / "keyframe-drafts" / "a.txt").write_text("mine")
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--no-execute"]) == 0
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--no-execute"]) == 0
    assert listing(out) == sorted([MANIFEST, "keyframe-drafts", *PLAN_FILES])
    assert (out / "keyframe-drafts" / "a.txt").read_text() == "mine"
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["format"] == "posplan.manifest/1"
    listed = {f["name"]: f["sha256"] for f in manifest["files"]}
    assert listed == {n: hashlib.sha256((out / n).read_bytes()).hexdigest() for n in PLAN_FILES}


@pytest.mark.parametrize("folder_name", ["chart.svg", "plan.json"])
def test_a_folder_in_the_way_stops_the_run_before_planning(tmp_path, capsys, folder_name):
    out = tmp_path / "out"
    (out / folder_name).mkdir(parents=True)
    (out / "keep.txt").write_text("mine")
    assert main(["plan", str(FLOOR), "--out", str(out)]) == 2
    _, stderr = capsys.readouterr()
    assert f"{out / folder_name}: is a folder, in the way of posplan's {folder_name}" in stderr
    assert "planning" not in stderr  # said before the planning starts
    assert listing(out) == sorted([folder_name, "keep.txt"])


def test_a_users_file_is_never_overwritten(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text('{"mine": true}')
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet"]) == 2
    _, stderr = capsys.readouterr()
    assert f"{out / 'plan.json'}: is in the way: posplan did not write it" in stderr
    assert "move it away, or choose another --out" in stderr
    assert listing(out) == ["plan.json"] and (out / "plan.json").read_text() == '{"mine": true}'


def test_a_file_the_user_changed_is_kept_and_no_longer_posplans(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--no-execute"]) == 0
    (out / "keyframe-1.png").write_bytes(b"edited by hand")
    assert main(["plan", str(OUT_OF_REACH), "--out", str(out)]) == 1
    _, stderr = capsys.readouterr()
    assert f"kept {out / 'keyframe-1.png'}: an earlier run wrote it, and it has changed" in stderr
    assert listing(out) == [MANIFEST, "keyframe-1.png", "plan.json"]
    assert (out / "keyframe-1.png").read_bytes() == b"edited by hand"
    # Now it is the user's: a plan that would write it stops, and changes nothing.
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet"]) == 2
    assert "keyframe-1.png: is in the way" in capsys.readouterr().err
    assert listing(out) == [MANIFEST, "keyframe-1.png", "plan.json"]


def test_a_manifest_cannot_name_a_file_outside_its_folder(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    digest = hashlib.sha256(b"precious").hexdigest()
    entry = {"name": "../victim.txt", "sha256": digest}
    (out / MANIFEST).write_text(json.dumps({"format": "posplan.manifest/1", "files": [entry]}))
    assert main(["plan", str(OUT_OF_REACH), "--out", str(out), "--quiet"]) == 2
    _, stderr = capsys.readouterr()
    assert f"{out / MANIFEST}: files[0]: not a file name and its SHA-256" in stderr
    assert victim.read_text() == "precious" and listing(out) == [MANIFEST]


def test_files_are_staged_inside_the_output_folder(tmp_path, capsys, monkeypatch):
    # Staging beside --out fails across filesystems (--out a mount point): it is inside.
    import posplan.motion.chart as chart

    seen: list[Path] = []
    real = chart.draw_chart

    def spy(entries, png, svg, **kw):
        seen.append(Path(png).parent)
        return real(entries, png, svg, **kw)

    monkeypatch.setattr(chart, "draw_chart", spy)
    out = tmp_path / "out"
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--no-execute"]) == 0
    (staging,) = seen
    assert staging.parent == out and staging.name.startswith(STAGING_PREFIX)
    assert no_staging_left(tmp_path, out) and listing(tmp_path) == ["out"]


def test_an_interruption_while_writing_leaves_nothing_behind(tmp_path, capsys, monkeypatch):
    import posplan.world.picture as picture

    def interrupted(*_args, **_kw):
        raise KeyboardInterrupt

    out = tmp_path / "out"
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--no-execute"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr(picture, "draw_scene", interrupted)
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--no-execute"]) == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    fresh = tmp_path / "fresh"
    assert main(["plan", str(FLOOR), "--out", str(fresh), "--quiet", "--no-execute"]) == 130
    assert capsys.readouterr().err.splitlines()[-1] == "interrupted"
    assert not fresh.exists() and listing(tmp_path) == ["out"]


def test_two_identical_runs_write_identical_files(tmp_path, capsys):
    # plan.json keeps the planning time (stats.seconds), which differs from run to run:
    # it is the one field left out of the comparison.
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert (
            main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--seed", "3", "--no-execute"])
            == 0
        )
    docs = [json.loads((out / "plan.json").read_text()) for out in (a, b)]
    assert docs[0]["run"] == {"posplan_version": __version__, "solver": "scipy-ik", "seed": 3}
    for doc in docs:
        assert doc["stats"].pop("seconds") > 0
    assert docs[0] == docs[1]
    for name in ("chart.svg", "chart.png", "keyframe-0.png", "keyframe-1.png"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_without_a_seed_the_run_records_the_tasks(tmp_path, capsys):
    assert main(["plan", str(OUT_OF_REACH), "--out", str(tmp_path / "p"), "--quiet"]) == 1
    doc = json.loads((tmp_path / "p" / "plan.json").read_text())
    assert doc["run"] == {"posplan_version": __version__, "solver": "scipy-ik", "seed": None}


@pytest.mark.parametrize("seed", ["-1", "4294967296", "1.5", "many"])
@pytest.mark.parametrize("command", ["plan", "explain", "demo"])
def test_a_bad_seed_is_named_exit_2(tmp_path, capsys, seed, command):
    args = {
        "plan": [str(FLOOR), "--out", str(tmp_path / "p")],
        "explain": [str(FLOOR)],
        "demo": ["--out", str(tmp_path / "p")],
    }[command]
    with pytest.raises(SystemExit) as exited:
        main([command, *args, "--seed", seed])
    assert exited.value.code == 2
    _, stderr = capsys.readouterr()
    assert "argument --seed: " in stderr and "Traceback" not in stderr
    assert "0 <= N < 2**32" in stderr or "whole number" in stderr
    assert listing(tmp_path) == []


def test_the_summary_rounds_to_the_millimetre(tmp_path, capsys):
    assert main(["plan", str(FLOOR), "--out", str(tmp_path / "p"), "--quiet", "--no-execute"]) == 0
    stdout, stderr = capsys.readouterr()
    assert stderr == ""  # --quiet: nothing at all on standard error
    motions = stdout[stdout.index("motions:") : stdout.index("key postures:")]
    assert "agent.pelvis, [0.55, 0, 0.927])" in motions  # was 5.5109105961630896e-17
    assert "e-" not in motions and "0000" not in motions and "-0," not in motions


def test_quiet_silences_library_warnings(tmp_path):
    # A planner that warns the way numpy and matplotlib do (a RuntimeWarning from a
    # division by zero, a UserWarning), run in a fresh interpreter so that warnings reach
    # standard error as they would for a user.
    code = (
        "import logging, sys, warnings\n"
        "import numpy as np\n"
        "import posplan.pipeline.plan_task as tp\n"
        "real = tp.plan_task\n"
        "def noisy(*a, **k):\n"
        "    warnings.warn('a matplotlib-like warning', UserWarning)\n"
        "    np.log(np.zeros(1))\n"
        "    logging.getLogger('matplotlib.font_manager').warning('a logged warning')\n"
        "    return real(*a, **k)\n"
        "tp.plan_task = noisy\n"
        "from posplan.cli.main import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    argv = [sys.executable, "-c", code, "plan", str(OUT_OF_REACH), "--out", str(tmp_path / "p")]
    loud = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert loud.returncode == 1
    assert "a matplotlib-like warning" in loud.stderr and "divide by zero" in loud.stderr
    assert "a logged warning" in loud.stderr
    quiet = subprocess.run([*argv, "--quiet"], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 1 and quiet.stderr == ""


def test_a_plan_with_no_motions_writes_an_empty_chart_and_exits_0(tmp_path, capsys, monkeypatch):
    # A goal that holds already (looking at what is in view): the planner's plan has no
    # motions. Built here from a real plan with its chart emptied.
    import posplan.pipeline.plan_task as tp

    real = tp.plan_task

    def nothing_to_do(*args, **kw):
        plan = real(*args, **kw)
        plan.result = dataclasses.replace(plan.result, chart=())
        plan.keyframes = plan.keyframes[:1]
        return plan

    monkeypatch.setattr(tp, "plan_task", nothing_to_do)
    out = tmp_path / "p"
    assert main(["plan", str(FLOOR), "--out", str(out), "--quiet", "--no-execute"]) == 0
    stdout, _ = capsys.readouterr()
    assert "motions:\n  none: the goal holds already\n" in stdout
    assert listing(out) == [MANIFEST, "chart.png", "chart.svg", "keyframe-0.png", "plan.json"]
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] == "success" and doc["motions"] == []
    assert NO_MOTION in (out / "chart.svg").read_text()


@pytest.mark.parametrize("command", ["plan", "explain", "scene"])
def test_rules_outside_the_tasks_folder_need_path(tmp_path, capsys, command):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "extra.rules").write_text("% nothing but a comment\n")
    (tmp_path / "task").mkdir()
    task = tmp_path / "task" / "task.toml"
    text = OUT_OF_REACH.read_text().replace("[task]\n", '[task]\nrules = ["../lib/extra.rules"]\n')
    task.write_text(text)
    out = ["--out", str(tmp_path / "out")] if command != "explain" else []
    argv = [command, str(task), *out]
    assert main(argv) == 2
    _, stderr = capsys.readouterr()
    assert "rules[0] '../lib/extra.rules' is outside the task's folder" in stderr
    assert f"pass its folder with --path {tmp_path / 'lib'}" in stderr
    expected = 0 if command == "scene" else 1  # the box is out of reach: no plan
    assert main([*argv, "--path", str(tmp_path / "lib")]) == expected


def test_looking_at_what_is_in_view_is_a_plan_with_no_motions(tmp_path, capsys):
    # The parcel is 1 m ahead on the floor, in the view cone from standing: nothing to do.
    task = tmp_path / "look.toml"
    task.write_text(
        FLOOR.read_text().replace('"pick-up(agent, parcel)"', '"look-at(agent, parcel)"')
    )
    out = tmp_path / "p"
    assert main(["plan", str(task), "--out", str(out), "--quiet"]) == 0
    stdout, _ = capsys.readouterr()
    assert stdout.startswith("plan for look-at(agent, parcel) (")
    assert "motions:\n  none: the goal holds already\n" in stdout
    assert stdout.rstrip().endswith("1 key posture")
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] == "success" and doc["motions"] == []
    assert NO_MOTION in (out / "chart.svg").read_text()


def test_imports_of_the_tasks_rules_from_outside_need_path_too(tmp_path, capsys):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "extra.rules").write_text("% nothing but a comment\n")
    (tmp_path / "task").mkdir()
    (tmp_path / "task" / "mine.rules").write_text('import "../lib/extra.rules".\n')
    task = tmp_path / "task" / "task.toml"
    text = OUT_OF_REACH.read_text().replace("[task]\n", '[task]\nrules = ["mine.rules"]\n')
    task.write_text(text)
    argv = ["explain", str(task)]
    assert main(argv) == 2
    _, stderr = capsys.readouterr()
    assert "mine.rules:1:" in stderr and "--path" in stderr
    assert main([*argv, "--path", str(tmp_path / "lib")]) == 1  # out of reach: no plan


PAPER = EXAMPLES / "paper_table" / "task.toml"
NUMBERS = re.compile(r"\[(-?[\d.]+(?:, -?[\d.]+){2})\]")


@pytest.fixture(scope="module")
def paper_plan(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("paper") / "out"
    assert main(["plan", str(PAPER), "--out", str(out), "--quiet", "--no-execute"]) == 0
    return json.loads((out / "plan.json").read_text())


@pytest.mark.xfail(
    not hasattr(placement_search, "REQUIRED_MARGIN"),
    strict=True,
    reason="the placement search does not yet hold the centre of mass 3 cm inside the support "
    "polygon (Balance(margin=REQUIRED_MARGIN) in solvers/discrete/search.py and viewing.py)",
)
def test_every_key_posture_after_the_start_keeps_the_balance_margin(paper_plan):
    frames = paper_plan["keyframes"][1:]
    assert frames and all(f["balance"]["required"] == 0.03 for f in frames)
    assert [f["balance"]["margin"] >= 0.03 - 1e-3 for f in frames] == [True] * len(frames)


def test_key_postures_report_their_support_heels_toes_and_comfort(paper_plan):
    for frame in paper_plan["keyframes"]:
        # The feet stay planted at every key posture: heels and toes on the floor.
        for point in ("left_heel", "left_toes", "right_heel", "right_toes"):
            assert abs(frame["points"][point][2]) <= 0.005, (frame["time"], point)
        support = frame["balance"]["support"]
        assert len(support) >= 4 and all(len(c) == 2 for c in support)
        assert frame["comfort"]["cost"] >= 0
    start, *_, final = paper_plan["keyframes"]
    assert start["balance"]["margin"] == pytest.approx(0.06, abs=0.005)  # standing: mid-feet
    assert start["comfort"] == {"cost": 0.0, "outside": {}, "inside_share": 1.0, "needed": []}
    # The final posture reaches with the left hand in a squat and bend: its arm and the
    # torso, hips, knees and ankles are what the task needs.
    needed = set(final["comfort"]["needed"])
    assert {"LeftArm.flexion", "LeftForeArm.flexion", "torso.flexion", "RightLeg.flexion"} <= needed
    assert not any(n.startswith("RightArm") for n in needed)


def test_each_motion_carries_the_numbers_of_its_target_and_its_pivot(paper_plan):
    motions = paper_plan["motions"]
    assert all(m["target"] is not None and m["pivot"] is not None for m in motions)
    for m in motions:
        target, text = m["target"], m["action"]
        written = [list(map(float, g.split(", "))) for g in NUMBERS.findall(text)]
        if m["primitive"] in ("move", "step", "walk"):
            assert target["kind"] == "position"
            assert target["point"] == pytest.approx(written[-1], abs=6e-4), text
        elif m["primitive"] == "orient":
            assert target["kind"] == "direction"
            u = target["direction"]
            assert sum(c * c for c in u) == pytest.approx(1.0, abs=1e-3)
            assert target["toward"][:2] == pytest.approx(written[-1][:2], abs=6e-4), text
            d = [b - a for a, b in zip(target["from"], target["toward"])]
            norm = sum(c * c for c in d) ** 0.5
            assert u == pytest.approx([c / norm for c in d], abs=1e-3), text
        else:
            assert target["kind"] == "object" and target["object"] in text
        # The pivot is the action's own (move, orient) or the moving part's declared one.
        if m["primitive"] in ("move", "orient"):
            assert text.split(", ")[1] == f"agent.{m['pivot']['part']}"
    steps = [m for m in motions if m["primitive"] == "step"]
    assert {m["pivot"]["part"] for m in steps} == {"left_toes", "right_toes"}
    # The body's turn faces the goal from where the pelvis was put: its heading is that of
    # the final posture's pelvis-to-goal direction on the ground, within the few degrees by
    # which the squat-and-bend moves the pelvis off its placement (some 5 cm, 0.5 m away).
    turn = next(m for m in motions if m["action"].startswith("orient(agent, agent.toes"))
    pelvis = paper_plan["keyframes"][-1]["points"]["pelvis"]
    goal = turn["target"]["toward"]
    heading = math.degrees(math.atan2(goal[1] - pelvis[1], goal[0] - pelvis[0]))
    assert turn["target"]["heading_deg"] == pytest.approx(heading, abs=8.0)
