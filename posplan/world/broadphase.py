"""The broad phase of the collision queries: which scene parts could be near a body segment
(paper §3.2: collision avoidance; DESIGN.md §9).

The parts' world-axis-aligned bounding boxes go into an R-tree (the ``rtree`` package, bulk
loaded once per scene); a query gives, for many query boxes at once, the parts whose boxes
overlap them. A capsule's query box is its own bounds grown by its radius and the cut-off
distance, so every part nearer than the cut-off is among the candidates, and the exact
distances (:mod:`posplan.world.distance`) are computed for those alone: the cost of a
full-body query grows with the number of nearby parts, and only logarithmically with the
rest of the scene.

Without ``rtree`` the same answer comes from testing every box (linear in the parts, but
vectorised); :attr:`PartTree.backend` (``"rtree"`` or ``"numpy"``) says which one a tree
uses. (trimesh's mesh distances need ``rtree`` in any case.)

A positioner asks again and again about capsules that move a little at a time (§3.2: every
step of the descent, every executed frame): :class:`NearbyPairs` asks the tree about boxes
grown by a margin and answers the queries that stay within them from those candidates.
"""

from __future__ import annotations

import numpy as np

from posplan.world.distance import GeometryError


class PartTree:
    """An R-tree over ``bounds`` (m, 2, 3): each part's ``[min, max]`` corners [m].

    ``backend`` is ``"auto"`` (the R-tree when ``rtree`` is installed), ``"rtree"`` or
    ``"numpy"`` (every box tested).
    """

    def __init__(self, bounds: np.ndarray, backend: str = "auto") -> None:
        if backend not in ("auto", "rtree", "numpy"):
            raise GeometryError(
                f"broad phase: backend must be 'auto', 'rtree' or 'numpy', got {backend!r}"
            )
        bounds = np.asarray(bounds, dtype=float).reshape(-1, 2, 3)
        if not np.all(np.isfinite(bounds)):
            raise GeometryError("broad phase: a part's bounding box holds non-finite numbers")
        if np.any(bounds[:, 0] > bounds[:, 1]):
            raise GeometryError(
                "broad phase: a part's bounding box has its minimum above its maximum"
            )
        self.bounds = bounds
        self.bounds.setflags(write=False)
        self._index = None
        self.backend = "numpy"
        if backend == "numpy":
            return
        try:
            from rtree import index
        except ImportError:  # optional: the linear test gives the same candidates
            if backend == "rtree":
                raise GeometryError(
                    "broad phase: backend 'rtree' needs the rtree package (pip install rtree)"
                ) from None
            return
        props = index.Property()
        props.dimension = 3
        items = ((i, (*lo, *hi), None) for i, (lo, hi) in enumerate(bounds))
        # Bulk ("stream") loading packs the tree well and takes one pass.
        self._index = index.Index(items, properties=props) if len(bounds) else None
        self.backend = "rtree"

    def __len__(self) -> int:
        return len(self.bounds)

    def pairs(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For query boxes ``lo``–``hi`` (n, 3) [m]: every (query, part) whose boxes overlap
        (touching counts), as two index arrays of equal length, grouped by query.
        """
        lo = np.ascontiguousarray(np.atleast_2d(lo), dtype=float)
        hi = np.ascontiguousarray(np.atleast_2d(hi), dtype=float)
        if lo.shape != hi.shape or lo.ndim != 2 or lo.shape[1] != 3:
            raise GeometryError(
                f"broad phase: query boxes must be (n, 3) and (n, 3), got {lo.shape} and {hi.shape}"
            )
        if len(self.bounds) == 0 or len(lo) == 0:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        if self._index is not None:
            ids, counts = self._index.intersection_v(lo, hi)
            query = np.repeat(np.arange(len(lo)), counts.astype(np.int64))
            return query, np.asarray(ids, dtype=int)
        overlap = np.all(
            (lo[:, None] <= self.bounds[None, :, 1]) & (hi[:, None] >= self.bounds[None, :, 0]),
            axis=2,
        )
        query, part = np.nonzero(overlap)
        return query, part

    def query(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The parts whose boxes overlap the one box ``lo``–``hi`` (3,) [m], sorted."""
        _, part = self.pairs(np.reshape(lo, (1, 3)), np.reshape(hi, (1, 3)))
        return np.sort(part)


class NearbyPairs:
    """:meth:`PartTree.pairs` for a set of query boxes that moves a little at a time (one
    capsule set through a descent's steps or an execution's frames).

    A query's boxes grown by ``slack`` [m] are asked of the tree once; while every later box
    stays inside its grown one, its pairs are the remembered candidates it overlaps, tested
    as the tree tests them (closed boxes): every part that overlaps it overlaps the grown box
    too, so the pairs and their order are the tree's own.
    """

    def __init__(self, tree: PartTree, slack: float = 0.05) -> None:
        self.tree, self.slack = tree, slack
        self._grown: tuple[np.ndarray, np.ndarray] | None = None
        self._pairs = (np.zeros(0, dtype=int), np.zeros(0, dtype=int))
        #: How many queries went to the tree (the others were answered from its last answer).
        self.asked = 0

    def pairs(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every (query, part) whose boxes overlap, as :meth:`PartTree.pairs` gives them."""
        grown = self._grown
        if (
            grown is None
            or grown[0].shape != lo.shape
            or (lo < grown[0]).any()
            or (hi > grown[1]).any()
        ):
            self._grown = grown = (lo - self.slack, hi + self.slack)
            self._pairs = self.tree.pairs(*grown)
            self.asked += 1
        query, part = self._pairs
        bounds = self.tree.bounds[part]
        keep = np.all((lo[query] <= bounds[:, 1]) & (hi[query] >= bounds[:, 0]), axis=1)
        return query[keep], part[keep]


def capsule_boxes(
    A: np.ndarray, B: np.ndarray, r: np.ndarray, cutoff: float
) -> tuple[np.ndarray, np.ndarray]:
    """Each capsule's query box: the bounds of A–B grown by its radius and ``cutoff`` [m]."""
    grow = (np.asarray(r, dtype=float) + cutoff)[:, None]
    return np.minimum(A, B) - grow, np.maximum(A, B) + grow


__all__ = ["NearbyPairs", "PartTree", "capsule_boxes"]
