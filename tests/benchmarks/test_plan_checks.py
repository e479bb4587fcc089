"""The independent physics checks of benchmarks/plan_checks.py pass a correct key posture and
catch planted defects: a hand 3 cm off its object, a forearm inside a table top, the centre of
mass 1 cm from the support polygon's edge, a walk into a closed enclosure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import plan_checks
import pytest
from plan_checks import capsules_of, check_plan, margin

from posplan.body import Pose, build_body

AGENT = """\
[task]
goal = "pick-up(agent, block)"

[agent]
name = "agent"
sex = "male"
stature = 1.75
mass = 75.0
position = [0.0, 0.0]
"""


def block(at: np.ndarray, size: float = 0.04) -> str:
    return f"""
[[object]]
name = "block"
position = [{at[0]}, {at[1]}, {at[2] - size / 2}]
  [[object.part]]
  name = "body"
  box = [{size}, {size}, {size}]
  at = [0.0, 0.0, {size / 2}]
"""


def standing() -> Pose:
    """The median man standing, his right arm raised forward to the horizontal."""
    body = build_body(1.75, 75.0, "male")
    q = body.neutral().copy()
    q[body.param_index["RightArm.flexion"]] = np.pi / 2
    return Pose(body, q)


def document(pose: Pose, target: np.ndarray, walk: tuple[float, float] | None = None) -> dict:
    """A plan.json of one key posture, the right hand's reach to ``target`` and a grasp."""
    body = pose.body
    points = {k: pose.point(k).tolist() for k in ("pelvis", "head", "left_hand", "right_hand")}
    points["com"] = np.asarray(pose.com()).tolist()
    x, y, z = (round(float(v), 4) for v in target)
    motions = [
        {"action": f"move(agent, agent.pelvis, agent.right_hand, [{x}, {y}, {z}])",
         "primitive": "move", "start": 0.0, "end": 1.0},
        {"action": "grasp(agent, agent.right_hand, block)", "primitive": "grasp",
         "start": 1.0, "end": 1.5},
    ]  # fmt: skip
    if walk is not None:
        step = {"action": f"walk(agent, [{walk[0]}, {walk[1]}, 0.9])", "primitive": "walk"}
        motions.insert(0, step | {"start": 0.0, "end": 0.0})
    posture = {p.name: float(v) for p, v in zip(body.params, pose.q)}
    return {"motions": motions, "keyframes": [{"time": 1.0, "posture": posture, "points": points}]}


def task(tmp_path: Path, *objects: str) -> Path:
    path = tmp_path / "task.toml"
    path.write_text(AGENT + "".join(objects), encoding="utf-8")
    return path


def test_a_hand_at_its_object_standing_balanced_passes(tmp_path):
    pose = standing()
    grip = pose.point("right_hand")
    report = check_plan(document(pose, grip), task(tmp_path, block(grip)), "block")
    assert report.ok, report.problems
    assert report.margins[0] > 0.05  # well inside the feet


def test_a_hand_3_cm_off_its_object_is_caught(tmp_path):
    pose = standing()
    grip = pose.point("right_hand")
    names, a, b, r = capsules_of(pose)
    k = names.index("right_hand")
    palm_bottom = min(a[k][2], b[k][2]) - r[k]
    at = np.array([grip[0], grip[1], palm_bottom - 0.03 - 0.02])  # its top 3 cm under the palm
    report = check_plan(document(pose, at), task(tmp_path, block(at)), "block")
    assert any("right_hand is 3.0 cm from the block" in p for p in report.problems), report.problems


def test_a_forearm_inside_a_table_is_caught(tmp_path):
    pose = standing()
    grip = pose.point("right_hand")
    elbow, wrist = pose.point("right_elbow"), pose.point("right_wrist")
    middle = (elbow + wrist) / 2
    table = f"""
[[object]]
name = "table"
position = [{middle[0] + 0.02}, {middle[1]}, 0.0]
  [[object.part]]
  name = "top"
  box = [0.1, 0.1, 0.04]
  at = [0.0, 0.0, {middle[2]}]
"""
    report = check_plan(document(pose, grip), task(tmp_path, block(grip), table), "block")
    assert any("right_forearm" in p and "inside table.top" in p for p in report.problems)


def test_a_centre_of_mass_1_cm_from_the_edge_is_caught(tmp_path, monkeypatch):
    pose = standing()
    grip = pose.point("right_hand")
    toes = max(pose.point("left_toes")[0], pose.point("right_toes")[0])
    leaning = np.array([toes - 0.01, 0.0, 0.9])
    real = plan_checks.pose_of

    def lean(body, posture):
        p = real(body, posture)
        p.com = lambda: leaning  # the centre of mass moved over the toes, nothing else
        return p

    monkeypatch.setattr(plan_checks, "pose_of", lean)
    doc = document(pose, grip)
    doc["keyframes"][0]["points"]["com"] = leaning.tolist()
    report = check_plan(doc, task(tmp_path, block(grip)), "block")
    assert report.margins[0] == pytest.approx(0.01, abs=1e-6)
    assert any("centre of mass 1.0 cm inside" in p for p in report.problems), report.problems


def test_a_walk_into_a_closed_enclosure_is_caught(tmp_path):
    pose = standing()
    grip = pose.point("right_hand")
    walls = """
[[object]]
name = "pen"
position = [3.0, 0.0, 0.0]
"""
    for name, size, at in (
        ("north", [1.2, 0.1, 2.0], [0.0, 0.55, 1.0]),
        ("south", [1.2, 0.1, 2.0], [0.0, -0.55, 1.0]),
        ("east", [0.1, 1.0, 2.0], [0.55, 0.0, 1.0]),
        ("west", [0.1, 1.0, 2.0], [-0.55, 0.0, 1.0]),
    ):
        walls += f'  [[object.part]]\n  name = "{name}"\n  box = {size}\n  at = {at}\n'
    path = task(tmp_path, block(grip), walls)
    inside = check_plan(document(pose, grip, walk=(3.0, 0.0)), path, "block")
    assert any("no way on foot" in p for p in inside.problems), inside.problems
    beside = check_plan(document(pose, grip, walk=(3.0, 1.2)), path, "block")
    assert not any("no way on foot" in p for p in beside.problems), beside.problems


def test_the_margin_is_signed_distance_to_the_polygon():
    square = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]])
    assert margin(np.array([0.1, 0.05]), square) == pytest.approx(0.05)
    assert margin(np.array([0.19, 0.05]), square) == pytest.approx(0.01)
    assert margin(np.array([0.23, 0.14]), square) == pytest.approx(-0.05)


@pytest.mark.parametrize("tail", ["", " (joint space)"])
def test_a_hand_move_is_read_as_planned_and_as_replanned_in_joint_space(tail: str) -> None:
    action = f"move(agent, agent.pelvis, agent.left_hand, [1, 0.1, 0.03]){tail}"
    hand, target = plan_checks.target_of({"primitive": "move", "action": action})
    assert hand == "left_hand" and target.tolist() == [1.0, 0.1, 0.03]
    pelvis = "move(agent, agent.toes, agent.pelvis, [0.7, 0.6, 0.5]) (joint space)"
    assert plan_checks.target_of({"primitive": "move", "action": pelvis}) is None
