"""The paper's remedy for the local-minimum problem (paper §3.3).

"The (negative) gradient of a potential function (with respect to the joint space) can be
viewed as a *force*." When two potentials' forces give a joint opposite orders ("bending the
pelvis requires the knee joint to be extended, while lowering the pelvis requires the knee
joint to be bended"), their weighted sum can vanish while neither potential does. The remedy:

1. find each force's *major contributors*, the joints whose component is at least
   :data:`MAJOR` of the force's largest component;
2. where major components of two forces have opposite signs, let the joint serve the force
   that has fewer *other* major contributors (the other force keeps its remaining joints);
3. rescale each force that lost joints back to its original magnitude, "increase the hip
   joint component of the bending force F1 when producing the new bending force".

:func:`allocate` returns, per potential, the joints it may use and the scale of its force.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: A joint is a major contributor to a force when its component is at least this fraction
#: of the force's largest component.
MAJOR = 0.25


def allocate(forces: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """For forces F_i (each over the same joints), a mask ``M`` (potentials × joints, 1 where
    potential i may use joint j) and scales ``s`` with ‖s_i M_i F_i‖ = ‖F_i‖.

    Forces of zero magnitude use no joint and keep scale 1.
    """
    F = np.array(forces, dtype=float)
    mask = np.ones_like(F)
    magnitude = np.abs(F)
    peak = magnitude.max(axis=1, keepdims=True)
    major = (magnitude >= MAJOR * peak) & (peak > 0)
    majors = major.sum(axis=1)
    for j in np.flatnonzero((major & (F > 0)).any(axis=0) & (major & (F < 0)).any(axis=0)):
        rivals = np.flatnonzero(major[:, j])
        # The joint serves the force with the fewest other major contributors; among equals,
        # the one that pulls hardest on it.
        winner = min(rivals, key=lambda i: (majors[i] - 1, -magnitude[i, j]))
        sign = np.sign(F[winner, j])
        for i in rivals:
            if np.sign(F[i, j]) != sign and majors[i] > 1:
                mask[i, j] = 0.0
    kept = np.linalg.norm(F * mask, axis=1)
    full = np.linalg.norm(F, axis=1)
    scale = np.where(kept > 0, full / np.where(kept > 0, kept, 1.0), 1.0)
    return mask, scale


def remedied_force(forces: Sequence[np.ndarray]) -> np.ndarray:
    """The combined force after the remedy, Σ s_i M_i F_i."""
    mask, scale = allocate(forces)
    return (np.array(forces) * mask * scale[:, None]).sum(axis=0)
