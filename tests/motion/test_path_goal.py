"""The ends of a whole-figure joint-space path where the feet stand now (paper §3.2, the
fall-back to a path planner; §3.3, the feet fixed and the centre of mass over them;
:mod:`posplan.motion.path_goal`, :mod:`posplan.motion.feet_projection`,
:mod:`posplan.motion.whole_body_path`): a key posture moved onto other feet stands on them, a
squat on its knees' limit is planted without leaving it, a lean is planted with the hips put
back over the feet, and a start that keeps only the frames' balance margin is taken as it is.
Lengths are metres, angles radians.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from posplan.body import Pose
from posplan.body.balance import margin
from posplan.body.joint_speeds import peak_speeds
from posplan.motion.feet_projection import BALANCE_SLACK, FEET_TOLERANCE, FeetProjection
from posplan.motion.footsteps import foot_placement
from posplan.motion.path_goal import key_where_the_feet_are
from posplan.motion.stepping import soles
from posplan.motion.whole_body_path import (
    BALANCE_MARGIN,
    figure_params,
    plan_whole_body_path,
)
from posplan.pipeline.task_loading import load_task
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
"""

#: Bent forward at the hips and the waist, both arms ahead: the centre of mass beyond the toes.
LEAN = {
    "torso__flexion": 1.39,
    "Hips__pitch": 0.6,
    "LeftArm__flexion": 1.5,
    "RightArm__flexion": 1.5,
}
SOLES = ("left_heel", "left_toes", "left_ball", "right_heel", "right_toes", "right_ball")


@pytest.fixture(scope="module")
def env(tmp_path_factory) -> Environment:
    path: Path = tmp_path_factory.mktemp("path_goal") / "empty.toml"
    path.write_text(TASK, encoding="utf-8")
    return Environment.from_task(load_task(path))


def _set(env: Environment, q: np.ndarray, **values: float) -> np.ndarray:
    q = np.array(q, dtype=float)
    for name, v in values.items():
        q[env.body.param_index[name.replace("__", ".")]] = v
    return q


def test_a_key_posture_moved_onto_other_feet_stands_on_them(env) -> None:
    body = env.body
    bent = _set(env, env.q, **{"torso__flexion": 0.4, "RightArm__flexion": 0.8})
    now = Pose(body, _set(env, env.q, **{"Hips__x": 0.7, "Hips__y": -0.4, "Hips__yaw": 2.0}))
    moved = Pose(body, key_where_the_feet_are(now, bent), hands=False)
    for p in SOLES:  # the figure moved as one: every sole point where the figure stands now
        assert np.linalg.norm(moved.point(p) - now.point(p)) < 1e-9, p
    for side in ("left", "right"):
        assert math.isclose(
            foot_placement(moved, side).heading, foot_placement(now, side).heading, abs_tol=1e-9
        )
    # The posture itself is the key's: the torso still bent, the arm still raised.
    index = body.param_index
    assert moved.q[index["torso.flexion"]] == pytest.approx(0.4)
    assert moved.q[index["RightArm.flexion"]] == pytest.approx(0.8)


def test_a_squat_on_its_knees_limit_is_planted_without_leaving_it(env) -> None:
    body = env.body
    index = body.param_index
    params = figure_params(body)
    knee = body.upper[index["LeftLeg.flexion"]]
    squat = _set(
        env,
        env.q,
        **{
            "LeftLeg__flexion": knee,
            "RightLeg__flexion": knee,
            "LeftUpLeg__flexion": 1.6,
            "RightUpLeg__flexion": 1.6,
        },
    )
    project = FeetProjection(body, squat, params)
    lowered = _set(env, squat, **{"Hips__z": squat[index["Hips.z"]] - 0.003})[params]
    planted = project(lowered)
    assert planted is not None, "a knee on its limit must not keep the feet from planting"
    r, _ = project.residual(planted)
    assert np.max(np.abs(r)) <= FEET_TOLERANCE
    assert np.all(planted >= project.lower - 1e-9) and np.all(planted <= project.upper + 1e-9)


def test_a_lean_is_planted_with_the_hips_back_over_the_feet(env) -> None:
    body = env.body
    params = figure_params(body)
    polygon = soles(env.pose)
    project = FeetProjection(body, env.q, params, polygon=polygon)
    lean = _set(env, env.q, **LEAN)[params]
    feet_only = project(lean)
    assert feet_only is not None
    off = margin(Pose(body, project.posture(feet_only), hands=False).com()[:2], polygon)
    assert off < 0.0, "the lean must put the centre of mass off the feet"
    balanced = project(lean, 0.02)
    assert balanced is not None
    pose = Pose(body, project.posture(balanced), hands=False)
    assert margin(pose.com()[:2], polygon) >= 0.02 - BALANCE_SLACK
    for p in SOLES:
        assert np.linalg.norm(pose.point(p) - env.pose.point(p)) < 1e-3, p
    names = [body.params[i].name for i in params]
    kept = [k for k, n in enumerate(names) if not n.startswith(("Hips", "Left", "Right"))]
    kept += [k for k, n in enumerate(names) if n.startswith(("LeftArm", "LeftHand"))]
    assert np.array_equal(balanced[kept], lean[kept]), "only the pelvis and the legs move"


def test_a_start_with_only_the_frames_margin_is_taken_as_it_is(env) -> None:
    body = env.body
    params = figure_params(body)
    polygon = soles(env.pose)
    project = FeetProjection(body, env.q, params, polygon=polygon)
    lean = _set(env, env.q, **LEAN)[params]
    start_x = project(lean, 0.003)  # a frame's posture: a few mm inside, less than the path's
    assert start_x is not None
    start = project.posture(start_x)
    own = margin(Pose(body, start, hands=False).com()[:2], polygon)
    assert own < BALANCE_MARGIN
    path = plan_whole_body_path(body, start, env.q, None, polygon, peak_speeds(body))
    assert path is not None
    assert np.allclose(path.values(0.0), start[params], atol=1e-9), "the start is kept"
    for tau in np.linspace(0.0, 1.0, 21):
        q = start.copy()
        q[params] = path.values(float(tau))
        assert margin(Pose(body, q, hands=False).com()[:2], polygon) >= own - 1e-3


def test_a_start_a_hair_outside_a_limit_is_taken_as_it_is(env) -> None:
    body = env.body
    index = body.param_index["RightForeArm.flexion"]
    start = env.q.copy()
    start[index] = body.lower[index] - 4e-7  # a frame's solve, to its tolerance
    bent = _set(env, env.q, **{"RightForeArm__flexion": 0.5})
    path = plan_whole_body_path(body, start, bent, None, soles(env.pose), peak_speeds(body))
    assert path is not None and path.way == "straight"
    assert abs(path.values(0.0)[list(path.params).index(index)] - start[index]) < 1e-6
