"""Replanning during execution (paper §3.1: a motion in danger of collision invokes a new
planning cycle, its end effector's primary goal disabled until the collision-avoiding goal is
met; §3.2: the joint-space fall-back), on hand-made scenes (:mod:`helpers.execution_scenes`):
the straight path of the hand from its start to its goal passes through a thin board that
neither end posture touches (and the head's variant: bent forward to under a shelf's front
edge); execution must replan at least once and still end clear, with the part at its goal,
and the same motions give the same frames.

Lengths are metres, times seconds.
"""

from __future__ import annotations

import numpy as np
from helpers.execution_scenes import (
    BEHIND_BOARD,
    HAND_MISS,
    UNDER_SHELF,
    check_standing_frames,
    collisions,
    frames_equal,
    goal_posture,
    hand_error,
    reach,
)

from posplan.body import Pose
from posplan.body.geometry import capsules
from posplan.motion.execute import execute
from posplan.motion.executed import Execution
from posplan.motion.monitor import DANGER
from posplan.motion.schedule import Motion
from posplan.world.environment import Environment


def test_the_replanning_scene_is_made_as_it_should_be(board: Environment) -> None:
    """The straight way of the hand from its start to its goal passes through the board,
    while the start posture and a goal posture are clear of it.
    """
    start = board.pose.point("right_hand")
    distance = board.geometry.point_distance_field(cutoff=1.0)
    way = start + np.linspace(0.0, 1.0, 201)[:, None] * (np.asarray(BEHIND_BOARD) - start)
    d, _ = distance(way)
    assert d.min() < 0.0, "the straight way of the hand must pass through the board"
    assert d[0] > 0.1 and d[-1] > 0.1
    assert board.geometry.collision_free(Pose(board.body, board.q))
    end = goal_posture(board, BEHIND_BOARD)
    assert np.linalg.norm(end.point("right_hand") - BEHIND_BOARD) < 0.005
    assert board.geometry.collision_free(end), board.geometry.colliding_parts(end)


def test_the_replanning_scene_replans_and_ends_clear_at_the_goal(
    board: Environment, around_the_board: Execution
) -> None:
    done = around_the_board
    assert len(done.cycles) >= 1, "the hand's straight way hits the board: a cycle is due"
    assert done.status == "complete", done.reason
    assert all(c.ok for c in done.cycles), [c.reason for c in done.cycles if not c.ok]
    assert any(c.kind in ("avoid", "joint-space") for c in done.cycles), [
        c.kind for c in done.cycles
    ]
    least = min(f.clearance for f in done.frames)
    assert least >= DANGER, f"a frame's capsule is {-least * 1000:.1f} mm inside the board"
    assert not collisions(board, done)
    error = hand_error(board, done, BEHIND_BOARD)
    assert error < HAND_MISS, f"the hand ends {error * 1000:.1f} mm from its goal"
    check_standing_frames(board, done)


def test_the_replanned_chart_goes_on_from_the_cycle(around_the_board: Execution) -> None:
    done = around_the_board
    assert done.status == "complete", done.reason
    replanned = [m for m in done.chart if m.origin == "replanned"]
    assert replanned, "the cycles' motions are in the executed chart"
    assert done.chart[0].origin == "planned" and done.chart[0].end <= done.cycles[0].time + 1e-9
    # Each cycle's motions start when it was made, and the last hand motion ends at the goal.
    for cycle in done.cycles:
        assert cycle.seconds >= 0.0 and cycle.replanned
    last = max((m for m in done.chart if m.part == "right_hand"), key=lambda m: m.end)
    assert last.point == BEHIND_BOARD
    assert abs(last.end - done.duration) < 1e-9


def test_the_head_under_a_shelf_replans_and_ends_clear_at_the_goal(shelf: Environment) -> None:
    """The head's variant: bent forward about the toes to under a shelf's front edge, its
    straight way takes the head's capsule through the edge, while the start posture and a
    goal posture are clear.
    """
    start = shelf.pose.point("head")
    radius = next(c.radius for c in capsules(shelf.body) if c.name == "head")
    distance = shelf.geometry.point_distance_field(cutoff=1.0)
    way = start + np.linspace(0.0, 1.0, 201)[:, None] * (np.asarray(UNDER_SHELF) - start)
    d, _ = distance(way)
    assert d.min() < radius - 0.03, "the head's capsule on its straight way meets the edge"
    assert shelf.geometry.collision_free(Pose(shelf.body, shelf.q))
    end = goal_posture(shelf, UNDER_SHELF, part="head", pivot="toes")
    assert shelf.geometry.collision_free(end), shelf.geometry.colliding_parts(end)
    action = "move(agent, agent.toes, agent.head, [0.4, 0, 1.3])"
    head = Motion(0, "move", action, 0.0, 1.5, "head", "toes", UNDER_SHELF)
    done = execute(shelf, [head], fps=30)
    assert done.cycles, "the head's straight way meets the shelf's edge: a cycle is due"
    assert done.status == "complete", done.reason
    assert min(f.clearance for f in done.frames) >= DANGER
    assert not collisions(shelf, done)
    last = Pose(shelf.body, done.frames[-1].q).point("head")
    error = float(np.linalg.norm(last - UNDER_SHELF))
    assert error < HAND_MISS, f"the head ends {error * 1000:.1f} mm from its goal"
    check_standing_frames(shelf, done)


def test_the_same_replanned_reach_gives_the_same_frames(
    board: Environment, around_the_board: Execution
) -> None:
    again = execute(board, [reach(BEHIND_BOARD, end=1.5)], fps=30)
    frames_equal(around_the_board, again)
