"""Mesh files of a task's parts: read within limits, checked, then simplified (DESIGN.md
§9, §11; ``docs/task-file.md``, "Meshes").

:func:`read_mesh` reads the file through :func:`posplan.input_files.read_bytes` (a regular
file within ``POSPLAN_MAX_MESH_MB``), counts the triangles that its header or its lines
announce before trimesh parses it, and has trimesh parse it *unprocessed*: trimesh's
processing drops a vertex ``v nan 0 0`` and every triangle that uses it, so the checks here
see the file as written. Then it checks that the mesh has triangles, finite vertices, at most
:func:`max_faces` triangles, and a size within :data:`MAX_EXTENT` once scaled; merges
duplicate vertices; and simplifies a mesh of more than :data:`SIMPLIFIED_FACES` triangles by
vertex clustering (:mod:`posplan.world.simplify`), since every collision query and the
picture cost in proportion to the triangles. Lengths are metres, in the part's own frame.
The file is parsed from memory, so a file that names others (an OBJ's material library, a
glTF's buffers) cannot make posplan read beyond it.
"""

from __future__ import annotations

import io
import os
import re
from dataclasses import dataclass

import numpy as np
import trimesh

from posplan.errors import PosplanError, UsageError
from posplan.input_files import read_bytes
from posplan.world.simplify import cluster_vertices

#: The most triangles a mesh file may hold, and the variable that raises it.
MAX_FACES = 1_000_000
MAX_FACES_VARIABLE = "POSPLAN_MAX_MESH_FACES"
#: Meshes with more triangles are simplified to at most this many for the collision queries,
#: the discovery of surfaces and the picture.
SIMPLIFIED_FACES = 5_000
#: The largest extent [m] of a part along any axis, and the farthest a coordinate may lie from
#: the part's origin [m] (the scene lies within 1 km of the world's origin).
MAX_EXTENT = 100.0
MAX_COORDINATE = 1000.0


class MeshFileError(PosplanError):
    """A mesh file that cannot be used; the message names the file as the task wrote it
    (the task-file reader adds the task file, the object and the part).
    """


@dataclass(frozen=True)
class MeshFile:
    """A checked mesh: ``mesh`` (scaled, simplified), the triangles of the file
    (``file_faces``) and how far [m] simplification may have moved a vertex (``moved``: 0
    when the mesh was kept as it is).
    """

    mesh: trimesh.Trimesh
    file_faces: int
    moved: float


def max_faces() -> int:
    """The cap on a mesh file's triangles in force (:data:`MAX_FACES` unless the variable
    :data:`MAX_FACES_VARIABLE` sets another).
    """
    raw = os.environ.get(MAX_FACES_VARIABLE)
    if not raw:
        return MAX_FACES
    try:
        value = int(raw)
    except ValueError:
        value = 0
    if value <= 0:
        raise UsageError(f"{MAX_FACES_VARIABLE}={raw!r}: give a positive number of triangles")
    return value


def read_mesh(
    path: os.PathLike[str] | str, name: str, scale: tuple[float, float, float], suffix: str
) -> MeshFile:
    """The mesh of file ``path`` (written ``name`` in the task, of format ``suffix``, e.g.
    ``obj``) scaled by ``scale``; a :class:`MeshFileError` at the first problem.
    """
    try:
        data = read_bytes(path, "mesh")
    except UsageError as exc:
        raise MeshFileError(f"mesh {name!r}: {str(exc).removeprefix(f'{path}: ')}") from None
    cap = max_faces()
    announced = announced_faces(data, suffix)
    if announced is not None and announced > cap:
        raise MeshFileError(_too_many(name, announced, cap))
    try:
        loaded = trimesh.load_mesh(io.BytesIO(data), file_type=suffix, process=False)
    except Exception as exc:  # noqa: BLE001 - trimesh's readers raise anything at a bad file
        detail = str(exc) or type(exc).__name__
        raise MeshFileError(f"mesh {name!r} cannot be read by trimesh: {detail}") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshFileError(f"mesh {name!r} holds no triangles")
    vertices = np.asarray(loaded.vertices, dtype=float)
    faces = np.asarray(loaded.faces, dtype=np.int64)
    bad = np.flatnonzero(~np.isfinite(vertices).all(axis=1))
    if len(bad):
        shown = ", ".join(f"{c:g}" for c in vertices[bad[0]])
        raise MeshFileError(
            f"mesh {name!r} has non-finite vertex coordinates ({len(bad)} "
            f"vertices; the first is vertex {bad[0] + 1}: {shown})"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshFileError(f"mesh {name!r} has a triangle that names a missing vertex")
    if len(faces) > cap:
        raise MeshFileError(_too_many(name, len(faces), cap))
    vertices = vertices * np.asarray(scale, dtype=float)
    _check_size(vertices[np.unique(faces)], name)
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    if len(mesh.faces) == 0:
        raise MeshFileError(f"mesh {name!r} holds no triangles")
    simple, moved = cluster_vertices(mesh, SIMPLIFIED_FACES)
    return MeshFile(simple, len(faces), moved)


def _check_size(used: np.ndarray, name: str) -> None:
    lo, hi = used.min(axis=0), used.max(axis=0)
    extent = float(np.max(hi - lo))
    if extent > MAX_EXTENT:
        raise MeshFileError(
            f"mesh {name!r} is {extent:.6g} m across once scaled; a part is "
            f"at most {MAX_EXTENT:g} m across (a file in millimetres needs "
            "scale = 0.001)"
        )
    far = float(np.max(np.abs(used)))
    if far > MAX_COORDINATE:
        raise MeshFileError(
            f"mesh {name!r} has vertices {far:.6g} m from the part's origin; "
            f"they must lie within {MAX_COORDINATE:g} m of it"
        )


def _too_many(name: str, faces: int, cap: int) -> str:
    return (
        f"mesh {name!r} has {faces:,} triangles, more than the {cap:,} posplan reads; "
        f"simplify it (posplan keeps {SIMPLIFIED_FACES:,} for planning anyway) or set "
        f"{MAX_FACES_VARIABLE} to raise the limit"
    )


_PLY_FACES = re.compile(rb"^element\s+face\s+(\d+)\s*$", re.MULTILINE)


def announced_faces(data: bytes, suffix: str) -> int | None:
    """The triangles a file says it holds, read without parsing it: an OBJ's ``f`` lines
    (each polygon counts once), a binary STL's count, an ASCII STL's facets, a PLY's
    ``element face``; ``None`` for other formats.
    """
    suffix = suffix.lower()
    if suffix == "obj":
        return data.count(b"\nf ") + data.count(b"\nf\t") + int(data.startswith(b"f "))
    if suffix == "stl":
        if len(data) >= 84:
            count = int.from_bytes(data[80:84], "little")
            if len(data) == 84 + 50 * count:
                return count
        return data.count(b"facet normal")
    if suffix == "ply":
        header = data[: data.find(b"end_header")] if b"end_header" in data else data[:4096]
        m = _PLY_FACES.search(header)
        return int(m[1]) if m else None
    return None
