"""The shapes the world and the solvers share (paper §3.2; DESIGN.md §7, §9): half-spaces,
boxes, a control point's region, and the scene's signed distance as a field. Lengths in metres.

The world builds them from the scene's geometry (:mod:`posplan.world.discovery` finds
"under the table top, away from the legs"; :mod:`posplan.world.collision` gives the distance
field); the solvers' placement problems carry them as constraints
(:mod:`posplan.solvers.goals`) and every backend meets them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HalfSpace:
    """The points x with n · x ≤ offset (``normal`` need not be unit; it is normalised)."""

    normal: tuple[float, float, float]
    offset: float


@dataclass(frozen=True)
class Box:
    """An axis-aligned box, ``lower`` ≤ x ≤ ``upper`` [m]."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]


@dataclass(frozen=True)
class Region:
    """Control point ``point`` must stay inside ``shape`` (``keep="inside"``) or out of it
    (``keep="outside"``), e.g. "under the table top" or "away from the legs" (paper §3.2).
    Met when the point is at most ``tolerance`` [m] on the wrong side.
    """

    name: str
    point: str
    shape: HalfSpace | Box
    keep: str = "inside"
    tolerance: float = 1e-4


#: A signed-distance callback: world points (n, 3) → distances (n,) [m] and gradients (n, 3).
DistanceField = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
