"""A new planning cycle from the state of execution (paper §3.1: a motion "in danger of
collision or not fulfilled" invokes a new planning cycle, "temporarily disabling the end
effector's primary goal while the collision-avoiding goal is achieved"; §3.2: the fall-back
to a joint-space path, Ching & Badler; :mod:`posplan.motion.replanning`).

Each test sets up a real :class:`~posplan.motion.execute.Executor` at its first frame and
calls :func:`~posplan.motion.replanning.replan` with a made-up trouble: a motion that falls
behind is given more time, a hand against a board is rerouted by a via point whose legs keep
clear of it, a motion rerouted too often gets a joint-space path, and what follows the
replanned motion follows on from its end. Lengths are metres, times seconds.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from posplan.body import Pose
from posplan.motion.execute import ExecutionBudgets, Executor, execute
from posplan.motion.frame_solve import Stance
from posplan.motion.monitor import DANGER, Trouble
from posplan.motion.replanning import AVOID_TRIES, LEG_CLEARANCE, SHORTEST, SLOWER, replan
from posplan.motion.schedule import Motion
from posplan.pipeline.task_loading import load_task
from posplan.solvers.goals import FeetFixed, JointLimits, PointGoal
from posplan.solvers.problem import placement_problem
from posplan.solvers.scipy_ik import ScipyIK
from posplan.world.environment import Environment
from posplan.world.grasp import hand_segments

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
name = "board"
kind = "furniture"
movable = false
position = [0.28, -0.2, 0.0]
  [[object.part]]
  name = "panel"
  box = [0.02, 0.6, 0.25]
  at = [0.0, 0.0, 0.825]
"""

#: The hand's goal behind the board's top edge (0.95 m high), and a block-less grasp after.
GOAL = (0.5, -0.2, 1.02)
FPS = 30.0
#: The finger capsules, left out of the clearance as the monitor leaves them out.
FINGERS = (hand_segments("left_hand") | hand_segments("right_hand")) - {"left_hand", "right_hand"}


@pytest.fixture(scope="module")
def env(tmp_path_factory) -> Environment:
    path: Path = tmp_path_factory.mktemp("replanning") / "board.toml"
    path.write_text(TASK, encoding="utf-8")
    return Environment.from_task(load_task(path))


def chart() -> list[Motion]:
    """A reach behind the board over [0, 1.2] s, then a hold of the hand over [1.2, 1.8] s."""
    reach = Motion(
        0,
        "move",
        "move(agent, agent.pelvis, agent.right_hand, goal)",
        0.0,
        1.2,
        "right_hand",
        "pelvis",
        GOAL,
        planned=0,
    )
    hold = Motion(
        1, "grasp", "grasp(agent, agent.right_hand, it)", 1.2, 1.8, "right_hand", planned=1
    )
    return [reach, hold]


def started(env: Environment) -> Executor:
    ex = Executor(env, chart(), FPS, ExecutionBudgets(), seed=0)
    ex._record(0.0, env.pose, Stance(), ())
    return ex


def hand_in_the_board(env: Environment) -> Pose:
    """The figure with the right hand's point in the board's top edge, where the straight way
    to the goal crosses it (the frame a look-ahead would find in trouble).
    """
    start = env.pose.point("right_hand")
    share = (0.28 - start[0]) / (GOAL[0] - start[0])
    inside = start + share * (np.asarray(GOAL) - start)
    problem = placement_problem(
        env.body,
        [PointGoal("right_hand", tuple(float(v) for v in inside), pivot="pelvis")],
        [FeetFixed(), JointLimits()],
        seed=env.q,
    )
    placement = ScipyIK(restarts=2, comfort_iterations=0, seed=0).solve(problem)
    pose = Pose(env.body, placement.posture)
    d, _ = env.geometry.point_distance_field()(pose.point("right_hand").reshape(1, 3))
    assert d[0] < 0.0, "the trouble pose has the hand in the board"
    return pose


def leg_clearance(env: Environment, a, b) -> float:
    """The least distance [m] from the scene of the straight leg a → b, its end left out."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    points = a + np.linspace(0.0, 1.0, 101)[:-1, None] * (b - a)
    d, _ = env.geometry.point_distance_field()(points)
    return float(d.min())


def test_a_motion_that_falls_behind_is_given_more_time(env: Environment) -> None:
    ex = started(env)
    t = 0.0
    cycle = replan(ex, Trouble("lag", "right_hand", 0, "the hand is behind"), t, env.pose)
    assert cycle.ok and cycle.kind == "slower" and cycle.time == t
    assert cycle.part == "right_hand" and cycle.seconds >= 0.0
    again = ex.schedule[-1]
    assert again.origin == "replanned" and again.point == GOAL
    assert again.start == pytest.approx(t)
    assert again.end == pytest.approx(t + max(SLOWER * 1.2, SHORTEST))
    hold = ex.schedule[1]
    assert hold.start == pytest.approx(again.end), "the hold follows on from the slower reach"
    assert hold.duration == pytest.approx(0.6)


def test_a_hand_against_the_board_is_rerouted_by_a_clear_via_point(env: Environment) -> None:
    ex = started(env)
    t = 0.0
    found = Trouble("blocked", "right_hand", 0, "the hand is against the board")
    cycle = replan(ex, found, t, hand_in_the_board(env))
    assert cycle.ok and cycle.kind == "avoid", cycle.reason
    assert len(cycle.replanned) == 2
    avoid, resume = ex.schedule[-2:]
    assert avoid.origin == resume.origin == "replanned"
    assert avoid.part == resume.part == "right_hand"
    # The avoiding goal first, the primary goal disabled until it is met, then resumed.
    assert avoid.start == pytest.approx(t) and avoid.point != GOAL
    assert resume.start == pytest.approx(avoid.end) and resume.point == GOAL
    assert ex.schedule[0].end <= t + 1e-9, "the motion in trouble stops where the cycle starts"
    primary = [m for m in ex.schedule if m.point == GOAL and m.duration > 1e-9]
    assert all(m.start >= avoid.end - 1e-9 for m in primary)
    # Both legs keep the hand's point clear of the board.
    here = env.pose.point("right_hand")
    assert leg_clearance(env, here, avoid.point) >= LEG_CLEARANCE - 1e-9
    assert leg_clearance(env, avoid.point, GOAL) >= LEG_CLEARANCE - 1e-9
    hold = ex.schedule[1]
    assert hold.start == pytest.approx(resume.end), "the hold follows on from the resumed reach"


def test_a_motion_rerouted_too_often_gets_a_joint_space_path_to_its_goal(
    env: Environment,
) -> None:
    ex = started(env)
    t = 0.0
    ex.attempts[("right_hand", 0)] = AVOID_TRIES
    found = Trouble("blocked", "right_hand", 0, "the hand is against the board")
    cycle = replan(ex, found, t, hand_in_the_board(env))
    assert cycle.ok and cycle.kind == "joint-space", cycle.reason
    moved = ex.schedule[-1]
    assert moved.origin == "replanned" and moved.index in ex.paths
    assert moved.start == pytest.approx(t) and moved.end > moved.start
    # The path's postures are clear of the board (the fingers excepted, as the monitor
    # excepts them) and its end puts the hand at the goal.
    body = env.body
    for s in np.linspace(moved.start, moved.end, 25):
        chain, values = ex.paths[moved.index](float(s))
        q = env.q.copy()
        q[chain] = values
        pose = Pose(body, q)
        hits = [
            c for c in env.geometry.colliding_parts(pose, margin=DANGER) if c.segment not in FINGERS
        ]
        assert not hits, f"{s:.2f} s: {hits}"
    chain, values = ex.paths[moved.index](moved.end)
    q = env.q.copy()
    q[chain] = values
    end = Pose(body, q).point("right_hand")
    assert np.linalg.norm(end - GOAL) < 0.01


def test_what_follows_a_joint_space_path_starts_when_the_path_ends(env: Environment) -> None:
    """The hand's next motion (the hold) follows on from the path: no idle gap in which the
    hand, with no goal, drifts from where the path put it.
    """
    ex = started(env)
    ex.attempts[("right_hand", 0)] = AVOID_TRIES
    found = Trouble("blocked", "right_hand", 0, "the hand is against the board")
    cycle = replan(ex, found, 0.0, hand_in_the_board(env))
    assert cycle.ok and cycle.kind == "joint-space", cycle.reason
    moved, hold = ex.schedule[-1], ex.schedule[1]
    gap = hold.start - moved.end
    assert -1e-9 <= gap <= 1.0 / FPS + 1e-9, (
        f"the path ends at {moved.end:.2f} s, the hold starts at {hold.start:.2f} s"
    )


def test_the_stopped_motion_keeps_its_start_in_the_executed_chart(env: Environment) -> None:
    """The motion in trouble ran from its start up to the cycle: the chart as executed keeps
    it there, before the motions the cycle put in (the primitives in the planned order).
    """
    ex = started(env)
    ex.attempts[("right_hand", 0)] = AVOID_TRIES
    found = Trouble("blocked", "right_hand", 0, "the hand is against the board")
    replan(ex, found, 0.0, hand_in_the_board(env))
    stopped = ex.schedule[0]
    assert stopped.start == pytest.approx(0.0) and stopped.end == pytest.approx(0.0)


def test_trouble_no_running_motion_can_clear_is_a_failed_cycle(env: Environment) -> None:
    ex = started(env)
    found = Trouble("collision", "head", None, "the head capsule is 5 mm inside the scene")
    cycle = replan(ex, found, 2.5, env.pose)  # after the chart: nothing runs
    assert not cycle.ok and not cycle.replanned
    assert "head" in cycle.reason


def test_an_executed_reach_past_the_board_records_its_cycles(env: Environment) -> None:
    """The issue's replanning scene executed whole: each cycle says when, why, what and how
    long, the cycles come in time order, and every frame after a cycle is clear.
    """
    reach = chart()[0]
    done = execute(env, [reach], fps=FPS)
    assert done.cycles, "the straight way hits the board's edge: at least one cycle"
    times = [c.time for c in done.cycles]
    assert times == sorted(times)
    for c in done.cycles:
        assert c.reason and c.part and c.seconds >= 0.0
        assert c.kind in ("slower", "avoid", "joint-space", "footsteps")
    assert done.status == "complete", done.reason
    assert min(f.clearance for f in done.frames) >= DANGER


def test_a_via_points_trouble_is_its_detoured_motions() -> None:
    from types import SimpleNamespace

    from posplan.motion.replanning import _detoured

    reach = Motion(
        0,
        "move",
        "move(agent, agent.toes, agent.pelvis, [0.3, 0, 0.6])",
        1.0,
        2.0,
        "pelvis",
        "toes",
        (0.3, 0.0, 0.6),
        planned=4,
    )
    via = Motion(
        1,
        "move",
        "move(agent, agent.toes, agent.head, [0.2, 0, 1.2])",
        1.0,
        1.4,
        "head",
        None,
        (0.2, 0.0, 1.2),
        origin="replanned",
    )
    resume = Motion(
        2,
        "move",
        reach.action,
        1.4,
        2.4,
        "pelvis",
        "toes",
        reach.point,
        planned=4,
        origin="replanned",
    )
    via2 = Motion(
        3,
        "move",
        "move(agent, agent.toes, agent.head, [0.2, 0, 1.3])",
        1.2,
        1.5,
        "head",
        None,
        (0.2, 0.0, 1.3),
        origin="replanned",
    )
    via_again = Motion(4, "move", via.action, 1.5, 1.9, "head", None, via.point, origin="replanned")
    ex = SimpleNamespace(schedule=[reach, via, resume, via2, via_again])
    assert _detoured(ex, via) == resume
    assert _detoured(ex, via_again) == resume  # a via point run again: its first's motion
    assert _detoured(ex, reach) is None and _detoured(ex, resume) is None
    assert _detoured(ex, via2) == resume  # a via point on the way to a via point
    lone = SimpleNamespace(schedule=[reach, replace(via2, index=1)])
    assert _detoured(lone, lone.schedule[1]) is None  # nothing put in after it


def test_a_joint_space_path_takes_whole_frames(env: Environment) -> None:
    """The path's time is rounded up to whole frames: what follows keeps to the frames'
    times (no frame a fraction of a period after the one before).
    """
    from posplan.motion.joint_space_cycle import schedule_path

    ex = started(env)
    reach = ex.schedule[0]

    def at(_: float) -> tuple[list[int], np.ndarray]:
        return list(range(len(env.q))), env.q

    schedule_path(ex, reach, 0.0, 1.21, at)  # longer than the 1.2 s the reach had
    path, hold = ex.schedule[-1], ex.schedule[1]
    assert path.index in ex.paths
    assert path.end == pytest.approx(37 / FPS)
    assert hold.start == pytest.approx(path.end), "the hold follows on from the path"
