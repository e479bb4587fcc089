"""Execution of the chart as motion (paper §3.1, the execution box of figure 3: the currently
relevant motions run, are watched, and a new planning cycle starts when one is in danger of
collision or is not fulfilled), on hand-made charts (:mod:`helpers.execution_scenes`):

- a standing reach and grasp with both feet planted: complete, the hand at its goal, no frame
  in collision (the frames' own clearance and, independently, the scene's collision queries
  on each frame's rebuilt posture), no foot sliding, the centre of mass over the soles, no
  joint faster than the published peaks;
- the same motions and seed give the same frames; frames come every 1/fps s.

The replanning scenes are in ``test_execute_replanning.py``. Lengths are metres, times seconds.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers.execution_scenes import (
    HAND_MISS,
    REACH_GOAL,
    check_standing_frames,
    collisions,
    frames_equal,
    hand_error,
    reach,
    reach_and_grasp,
)

from posplan.body import Pose
from posplan.motion.execute import execute
from posplan.motion.executed import Execution
from posplan.motion.monitor import DANGER
from posplan.motion.schedule import Motion
from posplan.world.environment import Environment

# -- (1) a standing reach and grasp -------------------------------------------------------------


def test_a_standing_reach_and_grasp_is_complete_with_the_hand_at_its_goal(
    stand: Environment, reached: Execution
) -> None:
    assert reached.status == "complete", reached.reason
    assert reached.reason is None
    error = hand_error(stand, reached, REACH_GOAL)
    assert error < HAND_MISS, f"the hand ends {error * 1000:.1f} mm from its goal"
    # The grasp held the hand there: it is still there at every frame of the grasp.
    body = stand.body
    for f in reached.frames:
        if f.time >= 1.2 - 1e-9:
            here = Pose(body, f.q).point("right_hand")
            assert np.linalg.norm(here - REACH_GOAL) < HAND_MISS, f.time
    assert reached.frames[-1].held is not None and reached.frames[-1].held.obj == "block"


def test_a_clear_reach_runs_as_planned(reached: Execution) -> None:
    """Nothing in the way: no replanning cycle, the chart executed as planned, in order."""
    assert not reached.cycles, [c.reason for c in reached.cycles]
    assert [m.primitive for m in sorted(reached.chart, key=lambda m: m.start)] == [
        "move",
        "grasp",
    ]
    assert all(m.origin == "planned" for m in reached.chart)
    assert [(m.start, m.end) for m in reached.chart] == [(0.0, 1.2), (1.2, 1.8)]


def test_a_standing_reach_is_collision_free(stand: Environment, reached: Execution) -> None:
    least = min(f.clearance for f in reached.frames)
    assert least >= DANGER, f"a frame's capsule is {-least * 1000:.1f} mm inside the scene"
    assert not collisions(stand, reached, grasped="block")


def test_a_standing_reach_keeps_the_feet_the_balance_and_the_joint_speeds(
    stand: Environment, reached: Execution
) -> None:
    check_standing_frames(stand, reached)


def test_a_reach_about_the_shoulder_ends_at_its_goal(stand: Environment) -> None:
    """The same reach about the right shoulder (the arm alone moves it): complete means the
    hand got there and the grasp took the block there.
    """
    goal = (0.42, -0.2, 1.0)
    done = execute(stand, reach_and_grasp(goal, pivot="right_shoulder"), fps=30)
    assert done.status == "complete", done.reason
    error = hand_error(stand, done, goal)
    assert error < HAND_MISS, (
        f"status complete but the hand ends {error * 1000:.0f} mm from its goal; cycles: "
        + "; ".join(f"{c.kind} at {c.time:.2f} s ({c.reason})" for c in done.cycles)
    )
    check_standing_frames(stand, done)


def test_a_reach_past_the_stands_edge_is_seen_as_a_collision(stand: Environment) -> None:
    """A reach to the block's near face whose straight way crosses the stand top's front
    edge with the palm point in the top: the scene's own collision query (the palm guard of
    :mod:`posplan.world.grasp`) calls that a collision, so execution must not let it happen
    unseen: either no frame collides, or execution did not end complete and clear.
    """
    goal = (0.42, -0.2, 0.97)
    done = execute(stand, reach_and_grasp(goal), fps=30)
    hits = collisions(stand, done, grasped="block")
    assert not hits, (
        f"status {done.status}, least frame clearance "
        f"{min(f.clearance for f in done.frames) * 1000:.1f} mm, yet the scene's query finds "
        f"{hits[:3]}"
    )


def test_a_pause_between_two_motions_keeps_the_feet_planted(stand: Environment) -> None:
    """Half a second with no motion running between a reach and a move of the other hand:
    the standing constraints hold in every frame, not only while a goal runs.
    """
    first = reach((0.3, -0.2, 1.0), end=1.0)
    shown = "move(agent, agent.pelvis, agent.left_hand, [0.1, 0.25, 0.9])"
    second = Motion(1, "move", shown, 1.5, 2.0, "left_hand", "pelvis", (0.1, 0.25, 0.9))
    done = execute(stand, [first, second], fps=30)
    assert done.status == "complete", done.reason
    check_standing_frames(stand, done)


def test_the_same_reach_gives_the_same_frames(stand: Environment, reached: Execution) -> None:
    frames_equal(reached, execute(stand, reach_and_grasp(REACH_GOAL), fps=30))


# -- (4) the frame rate ---------------------------------------------------------------------


@pytest.mark.parametrize("fps", [20, 7])
def test_frames_come_every_one_over_fps_from_zero_to_the_charts_end(
    stand: Environment, fps: int
) -> None:
    motions = [reach((0.3, -0.2, 1.0), end=1.8)]
    done = execute(stand, motions, fps=fps)
    assert done.status == "complete", done.reason
    assert done.fps == fps
    times = np.array([f.time for f in done.frames])
    end = max(m.end for m in done.chart)
    assert times[0] == 0.0 and abs(times[-1] - end) < 1e-9
    whole = times[:-1] if abs(end * fps - round(end * fps)) > 1e-9 else times
    assert np.allclose(whole, np.arange(len(whole)) / fps, atol=1e-9)
    assert np.all(np.diff(times) > 0.0) and np.all(np.diff(times) <= 1.0 / fps + 1e-9)
    assert len(times) == int(np.ceil(end * fps - 1e-9)) + 1


@pytest.mark.parametrize("fps", [0.0, -30.0, float("nan"), float("inf")])
def test_a_frame_rate_that_is_no_positive_number_is_refused(stand: Environment, fps: float) -> None:
    with pytest.raises(ValueError, match="fps"):
        execute(stand, [reach(REACH_GOAL)], fps=fps)


def test_an_empty_chart_is_one_frame_of_the_start_posture(stand: Environment) -> None:
    done = execute(stand, [], fps=30)
    assert done.status == "complete" and len(done.frames) == 1
    assert np.array_equal(done.frames[0].q, stand.q)


def test_each_frame_solve_counts_its_work(reached: Execution) -> None:
    assert len(reached.solve_evaluations) == len(reached.solve_seconds) > 0
    assert all(isinstance(n, int) and n >= 0 for n in reached.solve_evaluations)
    assert sum(reached.solve_evaluations) > len(reached.solve_evaluations)  # descents ran
