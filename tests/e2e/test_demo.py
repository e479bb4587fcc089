"""``posplan demo`` end to end: the paper's scenario, shipped in the package, planned by the
console script in a fresh process (paper §1, figure 1; DESIGN.md §10).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_demo_plans_the_papers_scenario_from_the_installed_package(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "posplan.cli.entry", "demo", "--quiet"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    out = tmp_path / "posplan-demo"
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] == "success" and doc["goal"] == "pick-up(agent, block)"
    assert (out / "chart.png").read_bytes().startswith(PNG)
    assert len(list(out.glob("keyframe-*.png"))) == len(doc["keyframes"]) >= 2
    assert run.stdout.startswith("plan for pick-up(agent, block)")
