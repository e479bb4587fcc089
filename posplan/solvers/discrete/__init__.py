"""The discrete search over the four control parameters (paper §3.2, Table 5, figures 4–6).

:func:`place_for_reach` binds the ground position, the forward orientation, the pelvis height
and the torso vector in that order, calls a positioner for each candidate and yields the
placements that meet every constraint, best first.
"""

from posplan.solvers.discrete.search import BodyPlacement, NoPlacementError, place_for_reach

__all__ = ["BodyPlacement", "NoPlacementError", "place_for_reach"]
