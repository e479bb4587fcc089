"""What the control points and the mass segments are measured on (paper §2.1; DESIGN.md §8):
a figure's measures, its joints and where each joint stands in the neutral posture [m].

:class:`~posplan.body.model.Body` is one; :mod:`posplan.body.control` and
:mod:`posplan.body.masses` read only this much of it while the body is being built, so that
they need not know the model that holds their results.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from posplan.body.anthropometry import Measures
from posplan.body.skeleton import Joint


class NeutralFigure(Protocol):
    """A figure standing in its neutral posture: heels on the ground, arms hanging, facing +x.

    ``joints`` in skeleton order, ``joint_index`` each joint's index by name, and
    ``neutral_positions`` (n, 3) [m] each joint's origin in the world.
    """

    @property
    def measures(self) -> Measures: ...

    @property
    def joints(self) -> tuple[Joint, ...]: ...

    @property
    def joint_index(self) -> dict[str, int]: ...

    @property
    def neutral_positions(self) -> np.ndarray: ...
