"""The joint-space cycle's guard on a path to a grasp (paper §3.2, the joint-space fall-back;
§3.1: the grasp's contact lets the hand touch its object, not pass through it): a path whose
palm goes deeper into the grasped object than at its end is not taken.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from helpers.execution_scenes import (
    BLOCK_CENTRE,
    OVER_THE_BLOCK,
    REACH_GOAL,
    STAND,
    environment,
    hand_posture,
    reach_and_grasp,
)

from posplan.body import Pose
from posplan.motion.holding import PALM_DEPTH, Holding
from posplan.motion.joint_space_cycle import _deeper_than_at_the_goal
from posplan.world.environment import Environment


@dataclass
class StraightPath:
    """A path through ``postures`` (k, n), each leg in equal time, over ``duration`` [s]."""

    postures: np.ndarray
    duration: float = 1.0

    @property
    def params(self) -> tuple[int, ...]:
        return tuple(range(self.postures.shape[1]))

    def values(self, tau: float) -> np.ndarray:
        legs = len(self.postures) - 1
        at = min(max(tau, 0.0), 1.0) * legs
        k = min(int(at), legs - 1)
        s = at - k
        return (1.0 - s) * self.postures[k] + s * self.postures[k + 1]


@pytest.fixture(scope="module")
def stand(tmp_path_factory) -> Environment:
    return environment(Path(tmp_path_factory.mktemp("cycle")), "stand", STAND)


def _executor(env: Environment) -> SimpleNamespace:
    return SimpleNamespace(
        holding=Holding(env), schedule=reach_and_grasp(REACH_GOAL), dt=1.0 / 30.0, body=env.body
    )


def test_a_path_through_the_grasped_object_is_refused(stand: Environment) -> None:
    ex = _executor(stand)
    inside, over = hand_posture(stand, BLOCK_CENTRE), hand_posture(stand, OVER_THE_BLOCK)
    path = StraightPath(np.array([stand.q, inside, over]))
    why = _deeper_than_at_the_goal(ex, 0.5, stand.pose, path)  # type: ignore[arg-type]
    assert why.startswith("the whole figure's path takes the right_hand ")
    assert "mm into the block, 0 mm at its end" in why


def test_a_path_that_ends_as_deep_as_it_goes_is_taken(stand: Environment) -> None:
    ex = _executor(stand)
    inside, over = hand_posture(stand, BLOCK_CENTRE), hand_posture(stand, OVER_THE_BLOCK)
    clear = StraightPath(np.array([stand.q, over]))
    assert _deeper_than_at_the_goal(ex, 0.5, stand.pose, clear) == ""  # type: ignore[arg-type]
    # Ending in the object, never deeper on the way than there (within PALM_DEPTH).
    path = StraightPath(np.array([stand.q, over, inside]))
    assert _deeper_than_at_the_goal(ex, 0.5, stand.pose, path) == ""  # type: ignore[arg-type]
    depth = ex.holding.capsule_depth(Pose(stand.body, inside), "right_hand", "block")
    assert depth > PALM_DEPTH


def test_no_grasp_ahead_no_guard(stand: Environment) -> None:
    ex = _executor(stand)
    ex.schedule = ex.schedule[:1]  # the reach alone
    inside, over = hand_posture(stand, BLOCK_CENTRE), hand_posture(stand, OVER_THE_BLOCK)
    path = StraightPath(np.array([stand.q, inside, over]))
    assert _deeper_than_at_the_goal(ex, 0.5, stand.pose, path) == ""  # type: ignore[arg-type]
