"""The scene along a vertical line: what lies over and under a point (paper §3.2: the block
"under the table"; Table 5's ``under`` and ``on-top-of``).

An object's *spans* at a ground point (x, y) are the height intervals [z_lo, z_hi] [m] where
the vertical line through it is inside one of the object's parts: exact for boxes and
spheres, from casting a ray up through the part's mesh for cylinders and meshes. Nothing here
knows a table's top from its legs: a table made of one mesh has the same spans as one made of
five boxes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from posplan.world.reach import TOLERANCE

if TYPE_CHECKING:
    from posplan.world.scene import Part, SceneObject

#: How near an upper face a thing's bottom must be to rest on it [m].
CONTACT = 0.01
#: Two ray hits nearer than this are one surface met at a shared edge [m].
SAME_HIT = 1e-7


def spans(obj: SceneObject, x: float, y: float) -> list[tuple[float, float]]:
    """The height intervals [m] in which the vertical line through (x, y) [m] is inside a
    part of ``obj``, sorted by their bottoms; a line along a face counts as inside.
    """
    out: list[tuple[float, float]] = []
    for part in obj.parts:
        lo, hi = part.bounds
        if not (
            lo[0] - TOLERANCE <= x <= hi[0] + TOLERANCE
            and lo[1] - TOLERANCE <= y <= hi[1] + TOLERANCE
        ):
            continue
        if part.kind == "box":
            span = _box_span(part, x, y)
            out.extend([span] if span else [])
        elif part.kind == "sphere":
            span = _sphere_span(part, x, y)
            out.extend([span] if span else [])
        else:
            out.extend(_cast_spans(part, x, y))
    return sorted(out)


def under_object(point: np.ndarray, obj: SceneObject) -> bool:
    """Whether ``point`` [m] lies under ``obj``: some part of it is over the point (its
    bottom at or above the point, so a point on an underside is under) and the point is
    not inside any of its parts.
    """
    found = spans(obj, float(point[0]), float(point[1]))
    z = float(point[2])
    if any(lo + TOLERANCE < z < hi - TOLERANCE for lo, hi in found):
        return False
    return any(lo >= z - TOLERANCE for lo, _ in found)


def on_top(point: np.ndarray, obj: SceneObject) -> bool:
    """Whether ``point`` [m] rests on an upper face of ``obj``: within :data:`CONTACT` above
    (or on) the top of one of its spans at the point, and inside none.
    """
    found = spans(obj, float(point[0]), float(point[1]))
    z = float(point[2])
    if any(lo + TOLERANCE < z < hi - TOLERANCE for lo, hi in found):
        return False
    return any(hi - TOLERANCE <= z <= hi + CONTACT for _, hi in found)


def _box_span(part: Part, x: float, y: float) -> tuple[float, float] | None:
    """The slab method in the box's frame, for the line (x, y, t), t ∈ ℝ."""
    rot, centre = part.pose[:3, :3], part.pose[:3, 3]
    origin = rot.T @ (np.array([x, y, 0.0]) - centre)
    direction = rot.T @ np.array([0.0, 0.0, 1.0])
    half = np.asarray(part.size) / 2.0
    lo, hi = -np.inf, np.inf
    for i in range(3):
        if abs(direction[i]) < 1e-12:
            if abs(origin[i]) > half[i] + TOLERANCE:
                return None
            continue
        a = (-half[i] - origin[i]) / direction[i]
        b = (half[i] - origin[i]) / direction[i]
        lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
    return (float(lo), float(hi)) if lo <= hi + TOLERANCE else None


def _sphere_span(part: Part, x: float, y: float) -> tuple[float, float] | None:
    centre, radius = part.pose[:3, 3], part.size[0]
    r2 = radius**2 - (x - centre[0]) ** 2 - (y - centre[1]) ** 2
    if r2 < -TOLERANCE:
        return None
    dz = float(np.sqrt(max(r2, 0.0)))
    return float(centre[2] - dz), float(centre[2] + dz)


def _cast_spans(part: Part, x: float, y: float) -> list[tuple[float, float]]:
    """Spans of a closed mesh from one upward ray: a hit on a face turned down enters the
    part, one on a face turned up leaves it. Hits of the same sense at one height are one
    surface met on a shared edge; a span is open while more faces have been entered than
    left.
    """
    mesh = part.world_mesh
    bottom = float(part.bounds[0][2]) - 1.0
    where, _, tri = mesh.ray.intersects_location(
        np.array([[x, y, bottom]]), np.array([[0.0, 0.0, 1.0]]), multiple_hits=True
    )
    if len(where) == 0:
        return []
    sense = np.where(mesh.face_normals[tri][:, 2] < 0.0, 1, -1)  # +1 enters, −1 leaves
    order = np.lexsort((-sense, where[:, 2]))  # at one height, enter before leaving
    z, sense = where[order, 2], sense[order]
    keep = np.ones(len(z), dtype=bool)
    keep[1:] = ~((np.diff(z) < SAME_HIT) & (sense[1:] == sense[:-1]))
    out, depth, opened = [], 0, 0.0
    for height, step in zip(z[keep], sense[keep], strict=True):
        if depth == 0 and step > 0:
            opened = float(height)
        depth = max(depth + int(step), 0)
        if depth == 0 and step < 0:
            out.append((opened, float(height)))
    return out
