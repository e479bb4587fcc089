"""Each primitive motion as a continuous goal over its interval (paper §3.1; §2.1, Tables 1-2:
a control point moved, or a vector oriented, about a pivot; :mod:`posplan.motion.tracks`).
"""

from __future__ import annotations

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.motion.approach import Approach
from posplan.motion.profiles import minimum_jerk
from posplan.motion.schedule import Motion
from posplan.motion.tracks import (
    END_TOLERANCE,
    GRIP_SHARE,
    LIFT_HEIGHT,
    MIDWAY_TOLERANCE,
    VECTOR_TOLERANCE,
    finger_params,
    grip,
    pivot_point,
    start_track,
)
from posplan.solvers.goals import PointGoal, VectorGoal

BODY = build_body()
NEUTRAL = Pose(BODY, BODY.neutral())
GOAL = (0.45, -0.25, 1.1)


def _move(part: str = "right_hand", pivot: str | None = "right_shoulder", **kw) -> Motion:
    return Motion(0, "move", "reach", 1.0, 3.0, part, pivot=pivot, point=GOAL, **kw)


def _moved(**params: float) -> Pose:
    q = BODY.neutral().copy()
    for name, value in params.items():
        q[BODY.param_index[name.replace("__", ".")]] += value
    return Pose(BODY, q)


def test_a_move_starts_where_the_part_is_and_ends_at_the_goal() -> None:
    track = start_track(_move(), NEUTRAL)
    hand = NEUTRAL.point("right_hand")
    np.testing.assert_allclose(track.origin, hand)
    np.testing.assert_allclose(track.target(0.0, NEUTRAL), hand, atol=1e-12)  # before
    np.testing.assert_allclose(track.target(1.0, NEUTRAL), hand, atol=1e-12)
    np.testing.assert_allclose(track.target(3.0, NEUTRAL), GOAL, atol=1e-12)
    np.testing.assert_allclose(track.target(5.0, NEUTRAL), GOAL, atol=1e-12)  # after
    # Half-way in time, half-way along the straight line; a quarter in, the profile's share.
    np.testing.assert_allclose(track.target(2.0, NEUTRAL), 0.5 * (hand + GOAL), atol=1e-12)
    s = minimum_jerk(0.25)
    np.testing.assert_allclose(
        track.target(1.5, NEUTRAL), (1 - s) * hand + s * np.array(GOAL), atol=1e-12
    )


def test_a_move_rides_with_its_pivot_as_the_pivot_moves() -> None:
    m = _move(pivot="pelvis")
    track = start_track(m, NEUTRAL)
    offset = NEUTRAL.point("right_hand") - NEUTRAL.point("pelvis")
    np.testing.assert_allclose(track.pivot_origin, NEUTRAL.point("pelvis"))
    carried = _moved(Hips__x=0.12, Hips__z=-0.05)
    moved_pelvis = carried.point("pelvis")
    assert np.linalg.norm(moved_pelvis - NEUTRAL.point("pelvis")) > 0.1
    # At s = 0 the target is the hand's start point carried with the pelvis.
    np.testing.assert_allclose(track.target(1.0, carried), moved_pelvis + offset, atol=1e-12)
    # Part-way, the share of the offset left shrinks toward the goal.
    s = minimum_jerk(0.25)
    expected = (1 - s) * (moved_pelvis + offset) + s * np.array(GOAL)
    np.testing.assert_allclose(track.target(1.5, carried), expected, atol=1e-12)
    # At the end it is the goal, wherever the pivot went.
    np.testing.assert_allclose(track.target(3.0, carried), GOAL, atol=1e-12)


def test_a_move_about_a_part_that_is_no_point_does_not_ride() -> None:
    # The prelude's ``torso`` is a part (the pivot of nothing by default) but no point.
    track = start_track(_move(pivot="torso"), NEUTRAL)
    assert track.pivot_origin is None
    carried = _moved(Hips__x=0.2)
    np.testing.assert_allclose(track.target(1.0, carried), NEUTRAL.point("right_hand"))


def test_pivot_points_of_pairs_and_unknown_names() -> None:
    toes = 0.5 * (NEUTRAL.point("left_toes") + NEUTRAL.point("right_toes"))
    np.testing.assert_allclose(pivot_point(NEUTRAL, "toes"), toes)
    feet = 0.5 * (NEUTRAL.point("left_foot") + NEUTRAL.point("right_foot"))
    np.testing.assert_allclose(pivot_point(NEUTRAL, "feet"), feet)
    np.testing.assert_allclose(pivot_point(NEUTRAL, "pelvis"), NEUTRAL.point("pelvis"))
    assert pivot_point(NEUTRAL, None) is None
    assert pivot_point(NEUTRAL, "") is None
    assert pivot_point(NEUTRAL, "torso") is None  # a prelude part, no control point
    assert pivot_point(NEUTRAL, "elbowpit") is None


def test_a_moves_goal_is_a_point_goal_held_tighter_at_its_end() -> None:
    track = start_track(_move(), NEUTRAL)
    mid = track.goal(2.0, NEUTRAL)
    assert isinstance(mid, PointGoal)
    assert mid.point == "right_hand" and mid.pivot == "right_shoulder" and mid.name == "reach"
    assert mid.tolerance == MIDWAY_TOLERANCE
    np.testing.assert_allclose(mid.target, track.target(2.0, NEUTRAL))
    end = track.goal(3.0, NEUTRAL)
    assert end.tolerance == END_TOLERANCE < MIDWAY_TOLERANCE
    np.testing.assert_allclose(end.target, GOAL)


def test_the_error_is_the_distance_from_the_track() -> None:
    track = start_track(_move(), NEUTRAL)
    assert track.error(1.0, NEUTRAL) == pytest.approx(0.0, abs=1e-12)
    gap = np.linalg.norm(np.array(GOAL) - NEUTRAL.point("right_hand"))
    assert track.error(3.0, NEUTRAL) == pytest.approx(gap)


def test_an_orient_turns_along_the_great_circle_toward_its_goal() -> None:
    goal = np.array([0.0, 1.0, 0.3]) / np.linalg.norm([0.0, 1.0, 0.3])
    m = Motion(0, "orient", "look", 0.0, 1.0, "view_vector", pivot="neck", direction=tuple(goal))
    track = start_track(m, NEUTRAL)
    assert track.is_vector
    np.testing.assert_allclose(track.origin, NEUTRAL.vector("view_vector"))
    angles = []
    for t in np.linspace(0.0, 1.0, 21):
        v = track.target(t, NEUTRAL)
        assert np.linalg.norm(v) == pytest.approx(1.0, abs=1e-9)
        angles.append(float(np.arccos(np.clip(v @ goal, -1.0, 1.0))))
    assert angles[0] == pytest.approx(np.arccos(NEUTRAL.vector("view_vector") @ goal))
    assert np.all(np.diff(angles) < 0.0)
    assert angles[-1] == pytest.approx(0.0, abs=1e-6)
    g = track.goal(0.5, NEUTRAL)
    assert isinstance(g, VectorGoal) and g.vector == "view_vector" and g.pivot == "neck"
    assert g.tolerance == VECTOR_TOLERANCE
    # The error is an angle [rad]: the whole turn at the end, from the neutral posture.
    assert track.error(1.0, NEUTRAL) == pytest.approx(angles[0], abs=1e-6)


def test_a_lift_raises_the_hand_by_its_height() -> None:
    m = Motion(0, "lift", "lift", 2.0, 3.0, "right_hand", obj="cube")
    hand = NEUTRAL.point("right_hand")
    track = start_track(m, NEUTRAL)
    assert track.lift == LIFT_HEIGHT
    np.testing.assert_allclose(track.target(2.0, NEUTRAL), hand)
    np.testing.assert_allclose(track.target(3.0, NEUTRAL), hand + (0.0, 0.0, LIFT_HEIGHT))
    np.testing.assert_allclose(track.target(2.5, NEUTRAL), hand + (0.0, 0.0, LIFT_HEIGHT / 2))
    low = start_track(m, NEUTRAL, lift=0.03)
    np.testing.assert_allclose(low.target(9.0, NEUTRAL), hand + (0.0, 0.0, 0.03))


@pytest.mark.parametrize("primitive", ["grasp", "release"])
def test_a_grasp_or_release_holds_the_hand_where_it_is(primitive: str) -> None:
    m = Motion(0, primitive, primitive, 0.0, 1.0, "left_hand", obj="cube")
    track = start_track(m, NEUTRAL)
    for t in (0.0, 0.5, 1.0):
        np.testing.assert_allclose(track.target(t, _moved(Hips__x=0.3)), track.origin)


def test_a_height_only_move_follows_the_height_and_draws_the_ground_point() -> None:
    m = Motion(0, "move", "rise", 0.0, 1.0, "pelvis", pivot="toes", point=(0.3, 0.0, 0.95))
    track = start_track(m, NEUTRAL)
    track.height_only = True
    start = NEUTRAL.point("pelvis")
    end = track.target(1.0, NEUTRAL)
    assert end[2] == pytest.approx(0.95)
    np.testing.assert_allclose(end[:2], (0.3, 0.0), atol=1e-12)
    mid = track.target(0.5, NEUTRAL)
    assert mid[2] == pytest.approx(0.5 * (start[2] + 0.95))
    # The error of a height goal is the height's only.
    assert track.error(1.0, NEUTRAL) == pytest.approx(abs(start[2] - 0.95))


def test_finger_params_are_the_finger_flexions_of_one_side() -> None:
    names = [p.name for p in BODY.params]
    for side, other in (("left", "Right"), ("right", "Left")):
        picked = [names[i] for i in finger_params(BODY, side)]
        assert len(picked) == 15  # five fingers, three flexions each
        prefix = f"{side.capitalize()}Hand"
        assert all(n.startswith(prefix) and n.endswith("flexion") for n in picked)
        assert f"{prefix}.flexion" not in picked  # the wrist is no finger
        assert not any("abduction" in n or n.startswith(other) for n in picked)
        assert f"{prefix}Thumb1.flexion" in picked and f"{prefix}Pinky3.flexion" in picked


def test_grip_closes_from_the_neutral_fingers_to_the_grip() -> None:
    rest = BODY.neutral()
    q = rest.copy()
    q[BODY.param_index["Hips.x"]] = 0.4
    fingers = finger_params(BODY, "right")
    open_ = grip(BODY, q, "right", 0.0)
    np.testing.assert_allclose(open_[fingers], rest[fingers])
    closed = grip(BODY, q, "right", 1.0)
    expected = rest[fingers] + GRIP_SHARE * (np.asarray(BODY.upper)[fingers] - rest[fingers])
    np.testing.assert_allclose(closed[fingers], expected)
    assert np.all(closed[fingers] > rest[fingers])
    half = grip(BODY, q, "right", 0.5)
    np.testing.assert_allclose(half[fingers], 0.5 * (rest[fingers] + expected))
    # Nothing else changes, the other hand's fingers included, and q itself is left alone.
    others = np.setdiff1d(np.arange(len(q)), fingers)
    np.testing.assert_array_equal(closed[others], q[others])
    assert q[fingers[0]] == rest[fingers[0]]


def test_an_approach_on_the_key_postures_way_comes_straight_in_to_where_that_way_ends() -> None:
    """A reach that goes the key postures' way (a path ending short of the goal, where the
    planner's posture has the hand) comes in along the approach's normal to the path's end,
    from the stand-off off it; its first leg is the path bent to end at the pre-grasp point.
    """
    start, end = NEUTRAL.point("right_hand"), np.array([0.4, -0.25, 1.12])
    track = start_track(_move(), NEUTRAL, approach=Approach(GOAL, (0.0, 0.0, 1.0), 0.1))
    track.path = lambda at: start + minimum_jerk((at - 1.0) / 2.0) * (end - start)
    split = track.approach.split(1.0, 3.0)  # type: ignore[union-attr]
    pregrasp = end + (0.0, 0.0, 0.1)
    np.testing.assert_allclose(track.target(1.0, NEUTRAL), start, atol=1e-12)
    np.testing.assert_allclose(track.target(split, NEUTRAL), pregrasp, atol=1e-12)
    np.testing.assert_allclose(track.target(3.0, NEUTRAL), end, atol=1e-12)
    for t in np.linspace(split, 3.0, 7):
        np.testing.assert_allclose(track.target(float(t), NEUTRAL)[:2], end[:2], atol=1e-12)
    # Half-way through the first leg: the path's point there, moved by the share of the bend.
    t = 1.0 + (split - 1.0) / 2.0
    s = minimum_jerk(0.5)
    np.testing.assert_allclose(
        track.target(t, NEUTRAL), start + s * (end - start) + s * (pregrasp - end), atol=1e-12
    )
