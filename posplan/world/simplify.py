"""Simplifying a triangle mesh by vertex clustering, so that a mesh part of a million
triangles costs the collision queries and the picture no more than one of a few thousand
(DESIGN.md §9, §11).

The mesh's bounding box is cut into cubic cells of side ``h`` [m]; the vertices of one cell
become one, the cell's vertex nearest the faces of the mesh's bounding box (an original
vertex, so the result lies on the original surface and keeps its bounding box), and the
triangles whose three corners fall into fewer than three cells vanish (Rossignac and
Borrel's clustering). ``h`` starts at the side for which the surface would cover
``max_faces / 2`` cells and grows by a quarter until at most
``max_faces`` triangles remain. No vertex moves by more than the cell's diagonal,
``h √3``, which :func:`cluster_vertices` returns. Numpy alone; deterministic. A closed
mesh may come out open where the cells pinch a thin wall: the planner then treats that
part's surface as a shell (unsigned distances, ``posplan.world.distance``).
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

#: How many times the cell grows before giving up (1.25 ** 60 ≈ 6.5e5: from a cell fitted to
#: the surface to one cell for the whole mesh, whatever the shape).
_ROUNDS = 60


def cluster_vertices(mesh: trimesh.Trimesh, max_faces: int) -> tuple[trimesh.Trimesh, float]:
    """``mesh`` with at most ``max_faces`` triangles (``max_faces`` ≥ 4), and how far [m]
    a vertex may have moved (the cell's diagonal). A mesh already small enough is returned
    as it is, with 0.
    """
    if len(mesh.faces) <= max_faces:
        return mesh, 0.0
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    lo = vertices.min(axis=0)
    span = float(np.max(vertices.max(axis=0) - lo))
    area = float(mesh.area)
    h = math.sqrt(2.0 * area / max_faces) if area > 0 else span / 2.0
    h = max(h, span * 1e-9, 1e-12)
    for _ in range(_ROUNDS):
        merged, inverse = _cells(vertices, lo, h)
        kept = _surviving(inverse[faces])
        if len(kept) <= max_faces:
            break
        h *= 1.25
    kept = _distinct(kept)
    out = trimesh.Trimesh(merged, kept, process=True)
    out.remove_unreferenced_vertices()
    return out, h * math.sqrt(3.0)


def _cells(vertices: np.ndarray, lo: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The vertex each occupied cell of side ``h`` keeps, and each vertex's cell."""
    keys = np.floor((vertices - lo) / h).astype(np.int64)
    dims = keys.max(axis=0) + 1
    if float(np.prod(dims.astype(float))) < 2.0**62:  # one integer per cell: a fast 1-D unique
        flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
        _, inverse = np.unique(flat, return_inverse=True)
    else:
        _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    # Each cell keeps its vertex nearest the faces of the mesh's bounding box (relative to
    # the box's half extents): an original vertex, so the result lies on the original
    # surface (a flat top stays flat), and the vertices that touch the box win their cells,
    # so the bounding box is kept exactly.
    hi = vertices.max(axis=0)
    centre, half = 0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 1e-12)
    rel = np.abs(vertices - centre) / half
    score = rel.max(axis=1) + 1e-3 * rel.sum(axis=1)
    order = np.lexsort((-score, inverse))
    first = order[np.r_[True, inverse[order][1:] != inverse[order][:-1]]]
    return vertices[first], inverse


def _surviving(faces: np.ndarray) -> np.ndarray:
    """The triangles whose corners lie in three different cells."""
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    return faces[(a != b) & (b != c) & (a != c)]


def _distinct(faces: np.ndarray) -> np.ndarray:
    """One of each triangle that clustering made twice (in file order, orientation kept)."""
    if len(faces) == 0:
        return faces
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return faces[np.sort(first)]
