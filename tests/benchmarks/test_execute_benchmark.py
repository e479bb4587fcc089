"""benchmarks/execute.py: every example task file once (the demo's scenario as
``paper_table``), and on one example its JSON with every figure it promises (issue 15,
"Measured, not asserted in tests": the figures are not judged here, only reported).
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCHMARKS = ROOT / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
try:  # as conftest.py imports the benchmark modules: the folder on the path only meanwhile
    execute = importlib.import_module("execute")
finally:
    sys.path.remove(str(BENCHMARKS))

EXECUTION_KEYS = {
    "status",
    "reason",
    "motion_s",
    "frames",
    "compute_s",
    "motion_per_compute",
    "frame_solve_ms",
    "frame_evaluations",
    "cycles",
    "joint_space",
}
PHYSICS_KEYS = {
    "frames",
    "worst_foot_slide_mm",
    "least_clearance_mm",
    "least_balance_margin_mm",
    "fastest_joint",
    "fastest_joint_share_of_peak",
    "problems",
    "first_problem",
}


def summary_work(doc: dict) -> float:
    return doc["summary"]["median_frame_evaluations"]


def test_every_example_task_file_is_measured_once():
    found = execute.examples()
    assert "paper_table" in found and "floor_object" in found and "shelf/reachable" in found
    assert "floor_object/weak_waist" in found
    real = [p.resolve() for p in found.values()]
    assert len(set(real)) == len(real)  # examples/paper_table/task.toml is the demo's file
    assert (ROOT / "posplan" / "demo" / "paper_table.toml").resolve() in real


def test_a_set_without_executions_summarises_to_nothing_measured():
    results = [
        {"task": "t", "kind": "k", "status": "no_plan", "execution": None, "physics": None},
    ]
    summary = execute.summary(results)
    assert summary["tasks"] == 1 and summary["executed"] == 0
    assert summary["complete_share"] is None and summary["median_motion_per_compute"] is None
    assert summary["joint_space"]["success_rate"] is None


@pytest.mark.slow
def test_one_example_gives_every_figure():
    run = subprocess.run(
        [sys.executable, str(BENCHMARKS / "execute.py"), "--only", "floor_object", "--count", "0"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert doc["fps"] == 30 and [t["task"] for t in doc["tasks"]] == ["floor_object"]
    task = doc["tasks"][0]
    assert task["status"] == "planned" and set(task["execution"]) == EXECUTION_KEYS
    ex = task["execution"]
    assert ex["status"] in ("complete", "stopped") and ex["frames"] > 0 and ex["motion_s"] > 0
    assert set(ex["frame_solve_ms"]) == {"median", "p95"}
    assert ex["frame_solve_ms"]["median"] <= ex["frame_solve_ms"]["p95"]
    work = ex["frame_evaluations"]
    assert set(work) == {"median", "mean", "p95"} and 1 <= work["median"] <= work["p95"]
    assert summary_work(doc) == work["mean"]
    assert set(ex["cycles"]) == {"count", "kinds", "median_ms"}
    assert sum(ex["cycles"]["kinds"].values()) == ex["cycles"]["count"]
    assert set(ex["joint_space"]) == {"cycles", "ok", "median_ms"}
    assert set(task["physics"]) == PHYSICS_KEYS and task["physics"]["frames"] == ex["frames"]
    summary = doc["summary"]
    assert summary["tasks"] == summary["executed"] == summary["checked"] == 1
    assert summary["median_motion_per_compute"] == ex["motion_per_compute"]
    assert 0.0 <= summary["complete_share"] <= 1.0
