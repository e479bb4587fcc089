"""Checking a task file's scene (DESIGN.md §9, §11; paper §1, figure 1), and the error that
every check of a task file raises, :class:`TaskError`, naming the file, the entry and the
field (the checks of the fields themselves are in :mod:`posplan.world.fields`).

- The geometry: the agent must not stand inside an object (:func:`agent_conflict`: its
  standing footprint, a vertical cylinder of :data:`FOOTPRINT_RADIUS` around its ground point
  up to its stature, against every part) and two objects may touch but not interpenetrate
  (:func:`first_overlap`: parts of different objects, deeper than :data:`TOUCH`).
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np

from posplan.errors import Diagnostic, PosplanError, escape_controls

if TYPE_CHECKING:
    import trimesh

    from posplan.world.scene import Part, Scene

#: Two objects may overlap this much [m] and still count as touching (a block resting on a
#: table top: the faces coincide up to rounding in the file).
TOUCH = 1e-3
#: The radius [m] of the agent's standing footprint: about half a shoulder breadth, so that
#: the feet, the hips and the hanging arms of a standing adult fit inside.
FOOTPRINT_RADIUS = 0.25


class TaskError(PosplanError):
    """A task file that cannot be used.

    ``path`` is the file as given; ``entry`` the table in error (``[agent]``,
    ``object 'table', part 'leg1'``; ``None`` for the file as a whole); ``field`` the field
    (``cylinder.radius``, ``position[1]``); ``line`` and ``column`` (1-based) are known for a
    TOML syntax error only, ``source_line`` is then the line itself. ``hint`` is a likely fix.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        message: str,
        *,
        entry: str | None = None,
        field: str | None = None,
        line: int | None = None,
        column: int | None = None,
        source_line: str = "",
        hint: str | None = None,
    ) -> None:
        self.path = str(path)
        self.message = message
        self.entry = entry
        self.field = field
        self.line = line
        self.column = column
        self.source_line = source_line
        self.hint = hint
        where = self.path if line is None else f"{self.path}:{line}:{column}"
        super().__init__(": ".join([where, *([entry] if entry else []), message]))

    def render(self) -> str:
        """One line; a syntax error also shows its line with a caret (STYLE.md habit 5)."""
        if self.line is not None and self.source_line:
            d = Diagnostic(
                "error",
                "toml-syntax",
                self.message,
                self.path,
                self.line,
                self.column or 1,
                1,
                self.source_line,
                self.hint,
            )
            return d.render()
        text = f"error: {self}" + (f"\n      = help: {self.hint}" if self.hint else "")
        return escape_controls(text)  # the file's own text may hold terminal escapes


# -- the agent's footprint ----------------------------------------------------------------


def agent_conflict(
    scene: Scene,
    position: tuple[float, float],
    stature: float,
    radius: float = FOOTPRINT_RADIUS,
) -> tuple[Part, float] | None:
    """The part nearest the agent's vertical axis among those that enter its standing
    footprint (the cylinder of ``radius`` [m] around ``position`` (x, y) [m], from
    :data:`TOUCH` above the floor up to ``stature`` [m]; a floor under the feet touches it
    only), with its horizontal distance [m] from the axis; ``None`` if every part is clear.
    """
    found: tuple[Part, float] | None = None
    for part in scene.parts:
        gap = footprint_gap(part, position, stature, radius)
        if gap is not None and (found is None or gap < found[1]):
            found = (part, gap)
    return found


def footprint_gap(
    part: Part, position: tuple[float, float], stature: float, radius: float = FOOTPRINT_RADIUS
) -> float | None:
    """The horizontal distance [m] from the vertical axis through ``position`` [m] to the
    part's piece between heights :data:`TOUCH` and ``stature`` [m], if it is below
    ``radius`` [m] (0 when the part encloses the axis); ``None`` otherwise.

    Exact for the part's triangle mesh: the projection of a solid clipped to a slab is the
    union of the projections of its clipped surface triangles, unless the solid encloses the
    axis, which a point test catches.
    """
    lo, hi = TOUCH, float(stature)
    b = part.bounds
    p = np.asarray(position, dtype=float)
    if b[1, 2] < lo or b[0, 2] > hi:
        return None
    if np.any(b[0, :2] - p >= radius) or np.any(p - b[1, :2] >= radius):
        return None
    mesh = part.world_mesh
    tri = mesh.triangles
    z = tri[:, :, 2]
    near = (z.max(axis=1) >= lo) & (z.min(axis=1) <= hi)
    near &= np.all(tri[:, :, :2].min(axis=1) - p < radius, axis=1)
    near &= np.all(p - tri[:, :, :2].max(axis=1) < radius, axis=1)
    best = math.inf
    for t in tri[near]:
        poly = _clip(_clip(list(t), lo, above=True), hi, above=False)
        if poly:
            best = min(best, _polygon_distance(p, np.array(poly)[:, :2]))
            if best == 0.0:
                return 0.0
    if best < radius:
        return float(best)
    mid = 0.5 * (max(lo, b[0, 2]) + min(hi, b[1, 2]))
    if mesh.is_watertight and bool(mesh.contains([[p[0], p[1], mid]])[0]):
        return 0.0
    return None


def _clip(poly: list[np.ndarray], z: float, above: bool) -> list[np.ndarray]:
    """The part of a convex 3-D polygon at or above (or below) height ``z`` (Sutherland and
    Hodgman's clipping against one plane).
    """
    out = []
    for a, b in zip(poly, poly[1:] + poly[:1]):
        ina, inb = (a[2] >= z, b[2] >= z) if above else (a[2] <= z, b[2] <= z)
        if ina:
            out.append(a)
        if ina != inb:
            out.append(a + (z - a[2]) / (b[2] - a[2]) * (b - a))
    return out


def _polygon_distance(p: np.ndarray, poly: np.ndarray) -> float:
    """The distance [m] from point ``p`` to a convex polygon (k × 2, in order, possibly
    degenerate to a segment or a point); 0 inside.
    """
    edges = np.roll(poly, -1, axis=0) - poly
    rel = p - poly
    if len(poly) >= 3:
        nxt = np.roll(poly, -1, axis=0)
        area = 0.5 * float(np.sum(poly[:, 0] * nxt[:, 1] - nxt[:, 0] * poly[:, 1]))
        cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
        if abs(area) > 1e-12 and np.all(cross * np.sign(area) >= 0.0):
            return 0.0
    length2 = np.einsum("ij,ij->i", edges, edges)
    t = np.clip(np.einsum("ij,ij->i", rel, edges) / np.where(length2 > 0, length2, 1.0), 0, 1)
    return float(np.min(np.linalg.norm(rel - t[:, None] * edges, axis=1)))


# -- objects that interpenetrate ----------------------------------------------------------

#: Tangent planes around a cylinder's axis (a multiple of 4, so that the axis-aligned ones are
#: exact); the polygon they bound is at most 0.03 % of the radius outside the circle.
_CYLINDER_SIDES = 128


def first_overlap(scene: Scene, touch: float = TOUCH) -> tuple[Part, Part, float] | None:
    """The first pair of parts of different objects (in file order) that interpenetrate by
    more than ``touch`` [m], with the depth [m]; ``None`` if there is none. Parts of one
    object may overlap (legs under a table top).

    The depth of two convex pieces is the diameter of the largest ball inside both, found by
    a linear program over their bounding planes (boxes exactly, cylinders and spheres by
    tangent planes, within 0.03 % and 0.3 % of the radius); a piece of a mesh that is not
    convex is tested by points on the other's surface (its vertices and an even sample)
    lying deeper than ``touch`` inside it, by trimesh's signed distance.
    """
    parts = scene.parts
    for j, b in enumerate(parts):
        for a in parts[:j]:
            if a.object == b.object or not _boxes_overlap(a.bounds, b.bounds, touch):
                continue
            depth = max(
                (
                    _depth(pa, pb)
                    for pa in _pieces(a)
                    for pb in _pieces(b)
                    if _boxes_overlap(pa.bounds, pb.bounds, touch)
                ),
                default=0.0,
            )
            if depth > touch:
                return a, b, depth
    return None


def _boxes_overlap(a: np.ndarray, b: np.ndarray, touch: float) -> bool:
    # A ball of diameter d inside both pieces lies in both boxes: they overlap by d on each axis.
    return bool(np.all(np.minimum(a[1], b[1]) - np.maximum(a[0], b[0]) > touch))


class _Piece:
    """A convex piece (``planes``: unit outward normals and offsets, n·x ≤ d inside) or a
    non-convex one (``planes`` is ``None``), with its world mesh and bounds.
    """

    def __init__(
        self,
        mesh: trimesh.Trimesh,
        planes: tuple[np.ndarray, np.ndarray] | None,
        bounds: np.ndarray | None = None,
    ) -> None:
        self.mesh = mesh
        self.planes = planes
        self.bounds = np.asarray(mesh.bounds if bounds is None else bounds, dtype=float)

    def depth_of(self, points: np.ndarray) -> np.ndarray:
        """How deep each point lies inside [m] (negative outside)."""
        if self.planes is not None:
            n, d = self.planes
            return np.min(d[None, :] - points @ n.T, axis=1)
        import trimesh

        return trimesh.proximity.signed_distance(self.mesh, points)

    def surface_points(self) -> np.ndarray:
        import trimesh

        sample, _ = trimesh.sample.sample_surface_even(self.mesh, 1000, seed=0)
        return np.vstack([self.mesh.vertices, sample])


def _pieces(part: Part) -> list[_Piece]:
    cached = part.__dict__.get("_overlap_pieces")
    if cached is None:
        cached = part.__dict__["_overlap_pieces"] = _build_pieces(part)
    return cached


def _build_pieces(part: Part) -> list[_Piece]:
    rot, centre = part.pose[:3, :3], part.pose[:3, 3]
    if part.kind == "box":
        n = np.vstack([rot.T, -rot.T])
        half = np.asarray(part.size) / 2.0
        return [_Piece(part.world_mesh, (n, n @ centre + np.tile(half, 2)), part.bounds)]
    if part.kind == "cylinder":
        r, h = part.size
        theta = np.arange(_CYLINDER_SIDES) * (2 * np.pi / _CYLINDER_SIDES)
        side = np.outer(np.cos(theta), rot[:, 0]) + np.outer(np.sin(theta), rot[:, 1])
        n = np.vstack([side, rot[:, 2], -rot[:, 2]])
        d = n @ centre + np.r_[np.full(_CYLINDER_SIDES, r), h / 2, h / 2]
        return [_Piece(part.world_mesh, (n, d), part.bounds)]
    if part.kind == "sphere":
        import trimesh

        n = np.vstack([trimesh.creation.icosphere(subdivisions=3).vertices, np.eye(3), -np.eye(3)])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return [_Piece(part.world_mesh, (n, n @ centre + part.size[0]), part.bounds)]
    pieces = []
    for comp in part.world_mesh.split(only_watertight=False):
        if comp.is_watertight and comp.is_convex:
            n = np.asarray(comp.face_normals)
            keep = np.linalg.norm(n, axis=1) > 0.5  # a degenerate triangle has no plane
            d = np.einsum("ij,ij->i", n[keep], comp.triangles[keep, 0])
            pieces.append(_Piece(comp, (n[keep], d)))
        else:
            pieces.append(_Piece(comp, None))
    return pieces


def _depth(a: _Piece, b: _Piece) -> float:
    """How deep [m] two pieces interpenetrate (≤ 0 when apart or touching)."""
    if a.planes is not None and b.planes is not None:
        from scipy.optimize import linprog

        # max s such that a point x lies s inside every plane of both: n·x + s ≤ d.
        n = np.vstack([a.planes[0], b.planes[0]])
        d = np.concatenate([a.planes[1], b.planes[1]])
        a_ub = np.hstack([n, np.ones((len(n), 1))])
        res = linprog(
            np.array([0.0, 0.0, 0.0, -1.0]),
            A_ub=a_ub,
            b_ub=d,
            bounds=[(None, None)] * 3 + [(None, 1e3)],
            method="highs",
        )
        return 2.0 * float(res.x[3]) if res.status == 0 else 0.0
    return float(
        max(np.max(b.depth_of(a.surface_points())), np.max(a.depth_of(b.surface_points())))
    )
