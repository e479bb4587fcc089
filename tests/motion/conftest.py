"""Fixtures of the execution tests: the hand-made scenes of
:mod:`helpers.execution_scenes`, built once per module, and the executions several tests read.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.execution_scenes import (
    BEHIND_BOARD,
    BOARD,
    REACH_GOAL,
    SHELF,
    STAND,
    environment,
    reach,
    reach_and_grasp,
)

from posplan.motion.execute import execute
from posplan.motion.executed import Execution
from posplan.world.environment import Environment


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("execute")


@pytest.fixture(scope="module")
def stand(folder: Path) -> Environment:
    return environment(folder, "stand", STAND)


@pytest.fixture(scope="module")
def board(folder: Path) -> Environment:
    return environment(folder, "board", BOARD)


@pytest.fixture(scope="module")
def shelf(folder: Path) -> Environment:
    return environment(folder, "shelf", SHELF)


@pytest.fixture(scope="module")
def reached(stand: Environment) -> Execution:
    return execute(stand, reach_and_grasp(REACH_GOAL), fps=30)


@pytest.fixture(scope="module")
def around_the_board(board: Environment) -> Execution:
    return execute(board, [reach(BEHIND_BOARD, end=1.5)], fps=30)
