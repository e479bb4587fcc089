"""Checking a task file's values (DESIGN.md §9, §11; paper §1, figure 1).

Two kinds of check, each failing with one :class:`TaskError` that names the file, the entry
and the field:

- the fields (:class:`FieldReader`): unknown names (with "did you mean"), types, finite
  numbers, positive sizes, vector lengths, and the mesh files (:meth:`FieldReader.mesh`:
  missing, unreadable by trimesh, empty);
- the geometry: the agent must not stand inside an object (:func:`agent_conflict`: its
  standing footprint, a vertical cylinder of :data:`FOOTPRINT_RADIUS` around its ground point
  up to its stature, against every part) and two objects may touch but not interpenetrate
  (:func:`first_overlap`: parts of different objects, deeper than :data:`TOUCH`).
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from posplan.errors import Diagnostic, PosplanError

if TYPE_CHECKING:
    import trimesh

    from posplan.world.scene import Part, Scene

#: Two objects may overlap this much [m] and still count as touching (a block resting on a
#: table top: the faces coincide up to rounding in the file).
TOUCH = 1e-3
#: The radius [m] of the agent's standing footprint: about half a shoulder breadth, so that
#: the feet, the hips and the hanging arms of a standing adult fit inside.
FOOTPRINT_RADIUS = 0.25
#: Names of the agent, objects and parts are atoms of the rule language (grammar.lark ATOM).
NAME = re.compile(r"[a-z][A-Za-z0-9_]*(?:-[a-z][A-Za-z0-9_]*)*\Z")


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
            d = Diagnostic("error", "toml-syntax", self.message, self.path, self.line,
                           self.column or 1, 1, self.source_line, self.hint)  # fmt: skip
            return d.render()
        return f"error: {self}" + (f"\n      = help: {self.hint}" if self.hint else "")


class FieldReader:
    """Reads typed fields of the task file at ``path``; every ``fail`` names the file, the
    entry (``[agent]``, ``object 'table', part 'top'``) and the field.
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, entry: str | None, field: str | None, message: str, hint: str | None = None
             ) -> TaskError:  # fmt: skip
        return TaskError(self.path, message, entry=entry, field=field, hint=hint)

    def fields(self, raw: dict[str, Any], entry: str | None, known: tuple[str, ...],
               prefix: str = "", what: str = "field") -> None:  # fmt: skip
        """Every key of ``raw`` is one of ``known``; else "unknown field" with a guess."""
        for key in raw:
            if key not in known:
                listed = ", ".join(f"'{prefix}{k}'" for k in known)
                guess = did_you_mean(key, known, prefix) or f"; expected one of {listed}"
                raise self.fail(entry, prefix + key, f"unknown {what} '{prefix}{key}'{guess}")

    def table(self, value: Any, entry: str | None, field: str | None, name: str,
              example: str = "") -> dict[str, Any]:  # fmt: skip
        if not isinstance(value, dict):
            such = f" such as {example}" if example else ""
            raise self.fail(entry, field, f"{name} must be a table{such}, got {show(value)}")
        return value

    def string(self, value: Any, entry: str | None, field: str) -> str:
        if not isinstance(value, str):
            raise self.fail(entry, field, f"{field} must be a string, got {show(value)}")
        return value

    def name(self, value: Any, entry: str | None, field: str = "name") -> str:
        text = self.string(value, entry, field)
        if not NAME.match(text):
            raise self.fail(entry, field, f"{field} {text!r} is not a name of the rule language:"
                            " start with a lowercase letter, then letters, digits, '_' or "
                            "single '-' between words")  # fmt: skip
        return text

    def number(self, value: Any, entry: str | None, field: str, unit: str = "", *,
               positive: bool = False, finite: bool = True) -> float:  # fmt: skip
        """A number (an integer or a float, not a Boolean), finite and, if asked, > 0."""
        unit = f" {unit}" if unit else ""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(entry, field, f"{field} must be a number{unit}, got {show(value)}")
        if finite and not math.isfinite(value):
            raise self.fail(entry, field, f"{field} must be a finite number{unit}, "
                            f"got {show(value)}")  # fmt: skip
        if positive and value <= 0:
            raise self.fail(entry, field, f"{field} must be positive, got {show(value)}")
        return float(value)

    def vector(self, value: Any, entry: str | None, field: str, n: int, unit: str = "", *,
               positive: bool = False) -> tuple[float, ...]:  # fmt: skip
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(entry, field, f"{field} must be a list of {n} numbers"
                            f"{' ' + unit if unit else ''}, got {show(value)}")  # fmt: skip
        return tuple(self.number(v, entry, f"{field}[{i}]", unit, positive=positive)
                     for i, v in enumerate(value))  # fmt: skip

    def mesh(self, name: str, entry: str, scale: tuple[float, float, float]) -> trimesh.Trimesh:
        """The mesh file ``name`` (relative to the task file) read by trimesh and scaled;
        a missing file, a format trimesh does not read, a file it fails on, or a mesh without
        triangles fails naming the part and the file.
        """
        import trimesh

        target = self.path.parent / name
        if not target.is_file():
            what = "is a folder" if target.is_dir() else "not found"
            raise self.fail(entry, "mesh", f"mesh file {name!r} {what} (looked for {target})")
        formats = sorted(trimesh.available_formats())
        suffix = "".join(target.suffixes[-2:]) if target.name.endswith(".tar.gz") else target.suffix
        if suffix.lower().lstrip(".") not in formats:
            raise self.fail(entry, "mesh", f"mesh {name!r}: trimesh reads no '{suffix}' files; "
                            f"it reads {', '.join('.' + f for f in formats)}")  # fmt: skip
        try:
            mesh = trimesh.load_mesh(target)
        except Exception as exc:  # noqa: BLE001 - trimesh's readers raise anything at a bad file
            detail = str(exc) or type(exc).__name__
            raise self.fail(entry, "mesh", f"mesh {name!r} cannot be read by trimesh: "
                            f"{detail}") from exc  # fmt: skip
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise self.fail(entry, "mesh", f"mesh {name!r} holds no triangles")
        if not np.isfinite(mesh.vertices).all():
            raise self.fail(entry, "mesh", f"mesh {name!r} has non-finite vertex coordinates")
        if scale != (1.0, 1.0, 1.0):
            mesh.apply_transform(np.diag([*scale, 1.0]))
        return mesh


def did_you_mean(word: str, known: Any, prefix: str = "") -> str:
    import difflib

    close = difflib.get_close_matches(word, list(known), n=1)
    return f"; did you mean '{prefix}{close[0]}'?" if close else ""


def show(value: Any) -> str:
    """A value as a message shows it: TOML's spelling for Booleans, tables by kind."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "[" + ", ".join(show(v) for v in value) + "]"
    if isinstance(value, str | int | float):
        return repr(value)
    return str(value)


# -- the agent's footprint ----------------------------------------------------------------


def agent_conflict(
    scene: Scene, position: tuple[float, float], stature: float,
    radius: float = FOOTPRINT_RADIUS,
) -> tuple[Part, float] | None:  # fmt: skip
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
            depth = max((_depth(pa, pb) for pa in _pieces(a) for pb in _pieces(b)
                         if _boxes_overlap(pa.bounds, pb.bounds, touch)), default=0.0)  # fmt: skip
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

    def __init__(self, mesh: trimesh.Trimesh, planes: tuple[np.ndarray, np.ndarray] | None,
                 bounds: np.ndarray | None = None) -> None:  # fmt: skip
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
        res = linprog(np.array([0.0, 0.0, 0.0, -1.0]), A_ub=a_ub, b_ub=d,
                      bounds=[(None, None)] * 3 + [(None, 1e3)], method="highs")  # fmt: skip
        return 2.0 * float(res.x[3]) if res.status == 0 else 0.0
    return float(max(np.max(b.depth_of(a.surface_points())),
                     np.max(a.depth_of(b.surface_points()))))  # fmt: skip
