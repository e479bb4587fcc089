"""What a replanning cycle reads and changes of a running execution (paper §3.1: the new
planning cycle starts from the current state of execution).

:class:`ExecutorState` is the part of :class:`~posplan.motion.execute.Executor` that
:mod:`posplan.motion.replanning` and :mod:`posplan.motion.walking_instead` use, so that they
need not import the executor that calls them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from posplan.body import Body, Pose
from posplan.motion.executed import Cycle
from posplan.motion.guide import Guide
from posplan.motion.holding import Holding
from posplan.motion.schedule import Motion
from posplan.world.environment import Environment


class ExecutorState(Protocol):
    """The executor as a replanning cycle sees it: the scene and figure, the chart as it is
    being executed (``schedule``, indices into it key ``tracks``, ``steps`` and ``paths``),
    the frames' postures so far, and the tries each kind of cycle has made (``attempts``).
    """

    env: Environment
    body: Body
    schedule: list[Motion]
    dt: float
    seed: int
    poses: list[Pose]
    tracks: dict[int, Any]
    steps: dict[int, Any]
    paths: dict[int, Callable[[float], tuple[list[int], np.ndarray]]]
    attempts: dict[tuple[str, int | str], int]
    holding: Holding
    guide: Guide
    height_only: set[int]
    keyed_paths: set[int]
    walked: set[int]
    cycles: list[Cycle]

    def running(self, t: float) -> list[Motion]: ...
