"""Hand-made scenes and charts for the execution tests (paper §3.1, execution), and the
checks the tests share: a figure beside a small stand with a block on it, a thin board across
the hand's straight way, a shelf board in front of the head; a reach and a grasp; the frames'
collisions by the scene's own queries, the standing feet, balance and joint speeds.

Lengths are metres, times seconds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from posplan.body import Pose
from posplan.body.balance import convex_polygon, margin, sole_corners
from posplan.body.joint_speeds import peak_speeds
from posplan.motion.executed import Execution
from posplan.motion.monitor import DANGER
from posplan.motion.schedule import Motion
from posplan.pipeline.task_loading import load_task
from posplan.solvers.body_clearance import scene_capsule_field
from posplan.solvers.goals import Balance, BodyClearance, FeetFixed, JointLimits, PointGoal
from posplan.solvers.problem import placement_problem
from posplan.solvers.scipy_ik import ScipyIK
from posplan.world.environment import Environment
from posplan.world.grasp import grasp_contact, hand_segments

AGENT = """
[task]
goal = "pick-up(agent, block)"

[agent]
name = "agent"
sex = "male"
stature = 1.75
position = [0.0, 0.0]
facing = 0.0
"""

#: A small stand in front and to the right of the agent, a 5 cm block on its top (0.92 m).
STAND = """
[[object]]
name = "stand"
kind = "furniture"
movable = false
position = [0.45, -0.2, 0.0]
  [[object.part]]
  name = "top"
  box = [0.3, 0.3, 0.04]
  at = [0.0, 0.0, 0.9]

[[object]]
name = "block"
kind = "toy"
movable = true
position = [0.45, -0.2, 0.92]
  [[object.part]]
  name = "body"
  box = [0.05, 0.05, 0.05]
  at = [0.0, 0.0, 0.025]
"""

#: A thin upright board (2 cm thick, 25 cm high, its top edge at 0.95 m) across the way
#: from the hand hanging beside the hip to a point behind and above it.
BOARD = """
[[object]]
name = "board"
kind = "furniture"
movable = false
position = [0.28, -0.2, 0.0]
  [[object.part]]
  name = "panel"
  box = [0.02, 0.6, 0.25]
  at = [0.0, 0.0, 0.825]
"""

#: A shelf board (2 cm thick, its top at 1.45 m) in front of the head, from 0.3 m ahead on.
SHELF = """
[[object]]
name = "shelf"
kind = "furniture"
movable = false
position = [0.5, 0.0, 0.0]
  [[object.part]]
  name = "board"
  box = [0.4, 0.8, 0.02]
  at = [0.0, 0.0, 1.44]
"""

#: The hand's goal at the block (just over its near top edge), and behind the board.
REACH_GOAL = (0.42, -0.2, 1.0)
BEHIND_BOARD = (0.5, -0.2, 1.02)
#: The head's goal under the shelf's front edge (the figure bent forward about the toes).
UNDER_SHELF = (0.4, 0.0, 1.3)
#: The sole points of a standing foot that must not slide.
SOLE_POINTS = ("heel", "ball", "toes", "foot")
#: How far [m] a standing foot may move over its stance (the issue's 5 mm).
FOOT_SLIDE = 0.005
#: How close [m] the hand must end to its goal (the issue's 1 cm).
HAND_MISS = 0.01


def environment(folder: Path, name: str, objects: str) -> Environment:
    path = folder / f"{name}.toml"
    path.write_text(AGENT + objects, encoding="utf-8")
    return Environment.from_task(load_task(path))


def reach(goal, pivot: str = "pelvis", end: float = 1.2) -> Motion:
    shown = ", ".join(f"{v:g}" for v in goal)
    action = f"move(agent, agent.{pivot}, agent.right_hand, [{shown}])"
    return Motion(0, "move", action, 0.0, end, "right_hand", pivot, tuple(goal))


def reach_and_grasp(goal, pivot: str = "pelvis") -> list[Motion]:
    """The reach, then a grasp of the block over [1.2, 1.8] s."""
    action = "grasp(agent, agent.right_hand, block)"
    grasp = Motion(1, "grasp", action, 1.2, 1.8, "right_hand", obj="block")
    return [reach(goal, pivot), grasp]


def hand_error(env: Environment, done: Execution, goal) -> float:
    last = Pose(env.body, done.frames[-1].q)
    return float(np.linalg.norm(last.point("right_hand") - np.asarray(goal)))


def collisions(env: Environment, done: Execution, grasped: str | None = None) -> list[str]:
    """Each frame's capsules deeper than DANGER inside the scene by the scene's own collision
    queries (the grasp's contact excepted, the fingers left out as the monitor leaves them).
    """
    contact = None
    if grasped is not None:
        contact = grasp_contact(env.scene, env.body, grasped, "right_hand")
    fingers = (hand_segments("left_hand") | hand_segments("right_hand")) - {
        "left_hand",
        "right_hand",
    }
    out = []
    for f in done.frames:
        pose = Pose(env.body, f.q)
        for c in env.geometry.colliding_parts(pose, margin=DANGER, contact=contact):
            if c.segment not in fingers:
                out.append(f"{f.time:.3f} s: {c.segment} {c.distance * 1000:.0f} mm in {c.part}")
    return out


def check_standing_frames(env: Environment, done: Execution) -> None:
    """Both feet planted the whole motion: no sole point moves more than FOOT_SLIDE, the
    centre of mass inside the soles' polygon, no parameter faster than its published peak.
    """
    body = env.body
    poses = [Pose(body, f.q) for f in done.frames]
    first = poses[0]
    for side in ("left", "right"):
        start = np.array([first.point(f"{side}_{n}") for n in SOLE_POINTS])
        worst = max(
            float(np.linalg.norm(np.array([p.point(f"{side}_{n}") for n in SOLE_POINTS]) - start))
            for p in poses
        )
        assert worst < FOOT_SLIDE, f"the {side} foot slides {worst * 1000:.1f} mm"
    polygon = convex_polygon(np.vstack([sole_corners(first, s)[:, :2] for s in ("left", "right")]))
    least = min(float(margin(p.com()[:2], polygon)) for p in poses)
    assert least >= 0.0, f"the centre of mass leaves the soles by {-least * 1000:.1f} mm"
    assert all(f.support == "both" for f in done.frames)
    q = np.array([f.q for f in done.frames])
    times = np.array([f.time for f in done.frames])
    speed = np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
    ratio = speed / peak_speeds(body)
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    assert ratio[k, j] <= 1.0 + 1e-9, (
        f"{body.params[j].name} at {speed[k, j]:.2f}/s between frames {k} and {k + 1}, "
        f"over its peak {peak_speeds(body)[j]:.2f}/s"
    )


def goal_posture(env: Environment, goal, part: str = "right_hand", pivot: str = "pelvis") -> Pose:
    """A posture of the standing figure with ``part`` at ``goal``, every capsule 1 cm clear
    of the scene (the key posture the planner would give).
    """
    field = scene_capsule_field(env.geometry, None)
    constraints = [FeetFixed(), Balance(), JointLimits(), BodyClearance("clear", field, 0.01)]
    problem = placement_problem(
        env.body, [PointGoal(part, tuple(goal), pivot=pivot)], constraints, seed=env.q
    )
    placement = ScipyIK(restarts=2, comfort_iterations=0, seed=0).solve(problem)
    assert placement.ok, placement.message
    return Pose(env.body, placement.posture)


def frames_equal(a: Execution, b: Execution) -> None:
    assert len(a.frames) == len(b.frames)
    for fa, fb in zip(a.frames, b.frames):
        assert fa.time == fb.time
        assert np.max(np.abs(fa.q - fb.q)) <= 1e-12, fa.time
    assert [c.to_json() | {"seconds": 0} for c in a.cycles] == [
        c.to_json() | {"seconds": 0} for c in b.cycles
    ]
    assert [m.to_json() for m in a.chart] == [m.to_json() for m in b.chart]


#: The block's centre on the stand (a 5 cm cube on a top at 0.92 m), and a point over it.
BLOCK_CENTRE = (0.45, -0.2, 0.945)
OVER_THE_BLOCK = (0.45, -0.2, 1.06)


def hand_posture(env: Environment, point) -> np.ndarray:
    """A standing posture with the right palm at ``point``, the scene not minded."""
    goal = PointGoal("right_hand", tuple(point), pivot="pelvis")
    problem = placement_problem(env.body, [goal], [FeetFixed(), JointLimits()], seed=env.q)
    placement = ScipyIK(restarts=2, comfort_iterations=0, seed=0).solve(problem)
    assert placement.ok, placement.message
    return np.array(placement.posture, dtype=float)
