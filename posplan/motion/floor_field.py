"""The floor under a swinging foot as part of the scene the positioner keeps clear of (paper
§3.3: the feet on the ground plane; §3.1, execution).

A standing foot is held on the floor by its anchors. A swinging foot has only its arc's goals,
and a frame that falls behind them compromises: the leg carried down with a lowering pelvis
would put the sole under the floor. :func:`with_floor` adds the floor to the capsule field
of the frame's clearance constraint for the swinging foot's capsules only: a capsule's
distance to the floor plane z = 0 is its lowest point's height, min(a_z, b_z) − radius, and
the constraint holds it at least the clearance margin above the floor less that margin, that
is on or above the floor. The foot's capsules lie on its sole, so their lowest point is the
sole's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from posplan.solvers.goals import CapsuleField

#: The foot's capsules, per side, whose lowest point is the sole's (posplan.body.geometry).
FOOT_CAPSULES = ("foot", "toes")


def floor_distance(
    A: np.ndarray, B: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each capsule's (ends ``A``, ``B`` (n, 3), radii ``r`` (n,) [m]) height above the
    floor plane z = 0 [m], its gradient with respect to the nearest axis point, and that
    point (the lower end).
    """
    lower_end = np.where((A[:, 2] <= B[:, 2])[:, None], A, B)
    distance = lower_end[:, 2] - r
    gradient = np.zeros_like(A)
    gradient[:, 2] = 1.0
    return distance, gradient, lower_end


def with_floor(field: CapsuleField | None, sides: Sequence[str], margin: float) -> CapsuleField:
    """``field`` (None: an empty scene, every capsule ``cutoff`` away) with the floor added
    for the capsules of the feet on ``sides``: those capsules answer the nearer of the scene
    and the floor, the floor counted ``margin`` [m] nearer than it is, so that a clearance
    constraint with that margin holds the sole on or above the floor, not ``margin`` above.
    """
    swinging = {f"{side}_{name}" for side in sides for name in FOOT_CAPSULES}

    def field_with_floor(
        A: np.ndarray, B: np.ndarray, r: np.ndarray, names: Sequence[str]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = len(A)
        if field is None:
            d, grad, point = np.full(n, np.inf), np.zeros((n, 3)), np.array(A, dtype=float)
        else:
            d, grad, point = (np.array(v, dtype=float) for v in field(A, B, r, names))
        rows = np.array([name in swinging for name in names], dtype=bool)
        if not rows.any():
            return _finite(d), grad, point
        fd, fg, fp = floor_distance(A[rows], B[rows], r[rows])
        fd = fd + margin
        nearer = fd < d[rows]
        at = np.flatnonzero(rows)[nearer]
        d[at], grad[at], point[at] = fd[nearer], fg[nearer], fp[nearer]
        return _finite(d), grad, point

    return field_with_floor


def _finite(d: np.ndarray) -> np.ndarray:
    """Distances with "nothing near" (infinite) as a large finite number, with no gradient
    (the constraint rows want finite numbers; such a row is never active).
    """
    return np.where(np.isfinite(d), d, 1.0)
