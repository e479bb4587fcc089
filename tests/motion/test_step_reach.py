"""Steps too long to take with the weight over the other foot (posplan.motion.step_reach)."""

import math

import pytest

from posplan.body import Pose, build_body
from posplan.motion.footsteps import foot_placement
from posplan.motion.schedule import Motion
from posplan.motion.step_reach import STEP_REACH, long_steps
from posplan.motion.stepping import LegReach

BODY = build_body()
POSE = Pose(BODY, BODY.neutral())
LIMIT = STEP_REACH * LegReach.of(BODY).length


def _step(index: int, side: str, x: float, y: float, start: float) -> Motion:
    action = f"step(agent, agent.{side}_foot, [{x}, {y}, 0])"
    return Motion(index, "step", action, start, start + 0.8, f"{side}_foot", point=(x, y, 0.0))


def test_the_limit_is_about_half_a_leg() -> None:
    # A leg from hip to ankle is 40-50 % of stature; a static step spans about half of it.
    assert 0.3 < LIMIT < 0.55


def test_a_long_step_is_found_and_a_short_one_is_not() -> None:
    left_y = foot_placement(POSE, "left").position[1]
    right_y = foot_placement(POSE, "right").position[1]
    far = _step(0, "left", LIMIT + 0.1, left_y, 0.0)
    # The right foot then closes up beside the left: a short step, though it travels far.
    close = _step(1, "right", LIMIT + 0.1, right_y, 0.8)
    found = long_steps([far, close], POSE, 0.0, 10.0)
    assert [s.motion.index for s in found] == [0]
    right_x = foot_placement(POSE, "right").position[0]
    span = math.hypot(LIMIT + 0.1 - right_x, left_y - right_y)
    assert found[0].span == pytest.approx(span, abs=1e-6)
    assert "left foot's step lands" in found[0].reason
    short = _step(0, "left", 0.6 * LIMIT, left_y, 0.0)
    assert long_steps([short], POSE, 0.0, 10.0) == []


def test_only_the_steps_starting_in_the_window_are_judged() -> None:
    left_y = foot_placement(POSE, "left").position[1]
    far = _step(0, "left", LIMIT + 0.2, left_y, 1.0)
    assert long_steps([far], POSE, 0.0, 1.0) == []
    assert len(long_steps([far], POSE, 1.0, 1.05)) == 1
    assert long_steps([far], POSE, 1.05, 2.0) == []
