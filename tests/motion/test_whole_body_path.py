"""The whole figure's joint-space path (paper §3.2, the fall-back to a path planner; §3.3,
the feet fixed and the centre of mass over them; :mod:`posplan.motion.whole_body_path`): from
standing to a squat-reach under a low board, whose straight joint-space way loses the balance
and puts the hand through the board, a path is found, and every posture on it has the feet
where they stood (< 1 mm), the centre of mass inside the support and no capsule in the scene.
Lengths are metres, angles radians, times seconds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from posplan.body import Pose
from posplan.body.balance import margin
from posplan.body.joint_speeds import peak_speeds
from posplan.motion.feet_projection import FeetProjection
from posplan.motion.joint_path import JointPathError
from posplan.motion.stepping import soles
from posplan.motion.whole_body_path import figure_params, plan_whole_body_path
from posplan.pipeline.task_loading import load_task
from posplan.solvers.body_clearance import clearance_shortfall, scene_capsule_field
from posplan.solvers.goals import Balance, BodyClearance, FeetFixed, JointLimits, PointGoal
from posplan.solvers.problem import placement_problem
from posplan.solvers.scipy_ik import ScipyIK
from posplan.world.environment import Environment

TASK = """
[task]
goal = "pick-up(agent, block)"

[agent]
name = "agent"
sex = "male"
stature = 1.75
position = [0.0, 0.0]
facing = 0.0

[[object]]
name = "bench"
kind = "furniture"
movable = false
position = [0.62, 0.0, 0.0]
  [[object.part]]
  name = "board"
  box = [0.6, 1.0, 0.03]
  at = [0.0, 0.0, 0.5]
"""

#: The right hand's goal under the board (its underside 0.485 m high, its edge at x 0.32).
UNDER = (0.45, -0.15, 0.25)
#: The sole points of both feet, the ones the planner keeps.
SOLES = ("left_heel", "left_toes", "left_ball", "right_heel", "right_toes", "right_ball")


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    path: Path = tmp_path_factory.mktemp("whole_body") / "bench.toml"
    path.write_text(TASK, encoding="utf-8")
    env = Environment.from_task(load_task(path))
    field = scene_capsule_field(env.geometry, None, cutoff=0.3)
    problem = placement_problem(
        env.body,
        [PointGoal("right_hand", UNDER, pivot="toes")],
        [
            FeetFixed(),
            Balance(0.02),
            JointLimits(),
            BodyClearance("clearance", field, margin=0.02),
        ],
        seed=env.q,
    )
    squat = ScipyIK(restarts=6, comfort_iterations=0, seed=0).solve(problem)
    assert squat.ok, squat.message  # the planner's key posture: balanced and clear
    return env, field, squat.posture


def test_the_straight_way_to_the_squat_reach_is_not_free(scene) -> None:
    env, field, squat = scene
    body = env.body
    params = figure_params(body)
    project = FeetProjection(body, env.q, params)
    a, b = env.q[params], squat[params]
    mid = Pose(body, project.posture(project(a + 0.5 * (b - a))))
    off_balance = margin(mid.com()[:2], soles(env.pose)) < 0.0
    c = BodyClearance("test", field, margin=0.0)
    shortfall = max(
        clearance_shortfall(c, body, Pose(body, project.posture(project(a + s * (b - a)))))[0]
        for s in (0.7, 0.8, 0.9)
    )
    assert off_balance and shortfall > 0.0, "the scene must make the straight way fail"


def test_a_squat_reach_under_the_board_keeps_feet_balance_and_clearance(scene) -> None:
    env, field, squat = scene
    body = env.body
    path = plan_whole_body_path(
        body, env.q, squat, field, soles(env.pose), peak_speeds(body), seed=0, max_seconds=12.0
    )
    assert path is not None, "no whole-figure path found"
    assert path.way != "straight"
    names = [body.params[i].name for i in path.params]
    assert {"Hips.z", "LeftUpLeg.flexion", "torso.flexion", "neck.flexion"} <= set(names)
    assert "RightArm.flexion" in names and not any("Index" in n for n in names)
    feet = {p: env.pose.point(p) for p in SOLES}
    polygon = soles(env.pose)
    clearance = BodyClearance("test", field, margin=0.0)
    taus = np.linspace(0.0, 1.0, 61)
    for tau in taus:
        q = env.q.copy()
        q[list(path.params)] = path.values(float(tau))
        pose = Pose(body, q)
        for p, x in feet.items():
            slide = float(np.linalg.norm(pose.point(p) - x))
            assert slide < 1e-3, f"tau {tau:.2f}: the {p} moved {1e3 * slide:.1f} mm"
        assert margin(pose.com()[:2], polygon) > 0.0, f"tau {tau:.2f}: off balance"
        shortfall, capsule, _ = clearance_shortfall(clearance, body, pose)
        assert shortfall <= 0.0, f"tau {tau:.2f}: the {capsule} is in the board"
    end = env.q.copy()
    end[list(path.params)] = path.values(1.0)
    assert np.linalg.norm(Pose(body, end).point("right_hand") - UNDER) < 0.01
    # Timed so that no joint passes its allowed speed (the published peaks, §3.1).
    dt = path.duration / (len(taus) - 1)
    values = np.array([path.values(float(t)) for t in taus])
    speeds = np.max(np.abs(np.diff(values, axis=0)), axis=0) / dt
    assert np.all(speeds <= peak_speeds(body)[list(path.params)])


def test_a_goal_posture_off_balance_is_refused_with_why(scene) -> None:
    env, field, squat = scene
    body = env.body
    leaning = squat.copy()
    leaning[body.param_index["torso.flexion"]] = body.lower[body.param_index["torso.flexion"]]
    with pytest.raises(JointPathError, match="goal posture"):
        plan_whole_body_path(body, env.q, leaning, field, soles(env.pose), peak_speeds(body))
