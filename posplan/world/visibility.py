"""Visibility: a view cone from the eyes and an occlusion ray through the scene (paper §3.2
and Table 5's ``within-view-of``; DESIGN.md §9).

The paper's agent "uses information only about objects that are within the view of the
agent"; a target is within view when it lies inside the cone about the view vector
(:func:`in_view_cone`) and no part of the scene stands between the eyes and it
(:meth:`SceneView.visible`). Rays are cast with trimesh's ray intersectors: Intel Embree's
(through ``embreex``) over all the parts' meshes concatenated once per scene when it is
installed, trimesh's own triangle intersector per part behind the broad phase otherwise;
:func:`ray_backend` says which.
"""

from __future__ import annotations

from collections.abc import Iterable
from math import cos, radians
from typing import TYPE_CHECKING

import numpy as np

from posplan.world.broadphase import PartTree
from posplan.world.distance import GeometryError

if TYPE_CHECKING:
    from posplan.world.scene import Scene

#: Hits within this distance [m] of the eye or of the target do not occlude: a target lying
#: on a face is seen, and so is one seen from an eye on a surface. Embree computes in single
#: precision, whose resolution at a few metres is about a micrometre.
SURFACE = 1e-5
#: Most surfaces one occlusion ray is marched through (a guard: far more than any scene's).
MAX_STEPS = 100_000
#: The backends :class:`SceneView` knows.
BACKENDS = ("embree", "triangle")


def ray_backend() -> str:
    """The ray intersector that ``backend="auto"`` uses: ``"embree"`` when trimesh finds
    Embree (the ``embreex`` package), else ``"triangle"`` (trimesh's pure-numpy one).
    """
    import trimesh.ray

    return "embree" if trimesh.ray.has_embree else "triangle"


def _point(value: object, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise GeometryError(f"{name}: must be a point (x, y, z) [m], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{name}: holds non-finite numbers")
    return arr


def in_view_cone(eye, view_dir, target, half_angle_deg: float) -> bool:
    """Whether ``target`` [m] lies within ``half_angle_deg`` [deg] of the direction
    ``view_dir`` (any length) from ``eye`` [m], the boundary included. A target at the eye
    itself counts as in view (there is nothing to turn towards).
    """
    eye, target = _point(eye, "eye"), _point(target, "target")
    direction = _point(view_dir, "view_dir")
    if not 0.0 <= half_angle_deg <= 180.0:
        raise GeometryError(f"half_angle_deg: must lie in [0, 180] [deg], got {half_angle_deg!r}")
    norm = float(np.linalg.norm(direction))
    if norm < 1e-12:
        raise GeometryError("view_dir: must not be the zero vector")
    to = target - eye
    dist = float(np.linalg.norm(to))
    if dist < 1e-12:
        return True
    # cos θ ≥ cos α, with a hair of slack so that a target on the cone's boundary is in.
    return float(direction @ to) / (norm * dist) >= cos(radians(half_angle_deg)) - 1e-12


class SceneView:
    """A ray intersector over the scene, built once per scene.

    ``backend`` is ``"auto"`` (:func:`ray_backend`), ``"embree"`` or ``"triangle"``. Embree
    takes every part's mesh concatenated into one, and its own bounding-volume tree keeps a
    ray's cost nearly independent of the scene's size. trimesh's triangle intersector clips
    a ray's candidates to the box from its origin to the mesh's far bounds, which over one
    big mesh means most of the scene; so with it the parts whose boxes meet the segment are
    found first (:class:`~posplan.world.broadphase.PartTree`) and cast against one by one,
    each with its own intersector (built when first needed).
    """

    def __init__(self, scene: Scene, backend: str = "auto") -> None:
        import trimesh

        if backend not in ("auto", *BACKENDS):
            raise GeometryError(
                f"backend: expected 'auto', 'embree' or 'triangle', got {backend!r}"
            )
        chosen = ray_backend() if backend == "auto" else backend
        if chosen == "embree" and ray_backend() != "embree":
            raise GeometryError("backend: 'embree' needs the embreex package (pip install embreex)")
        self.scene = scene
        self.backend = chosen
        self.keys = tuple(p.key for p in scene.parts)
        self._rays = None
        self._tree = None
        self._part_rays: dict[int, object] = {}
        if not scene.parts:
            return
        if chosen == "triangle":
            self._tree = PartTree(np.array([p.bounds for p in scene.parts]))
            return
        from trimesh.ray.ray_pyembree import RayMeshIntersector

        meshes = [p.world_mesh for p in scene.parts]
        # Which part each triangle of the concatenation came from.
        self.face_part = np.repeat(np.arange(len(meshes)), [len(m.faces) for m in meshes])
        self.face_part.setflags(write=False)
        self.mesh = trimesh.util.concatenate(meshes)
        # Each triangle's plane, for the hit distances (plain arrays: trimesh's cached
        # properties check the mesh's hash on every access).
        self._corner = np.array(self.mesh.triangles[:, 0], dtype=float)
        self._normal = np.array(self.mesh.face_normals, dtype=float)
        self._rays = RayMeshIntersector(self.mesh)

    def _skipped(self, ignore_parts: Iterable[str]) -> np.ndarray:
        """A mask over the parts named in ``ignore_parts`` (object names or part keys)."""
        return self.scene.part_mask(ignore_parts, "ignore_parts")

    def _along(self, eye: np.ndarray, unit: np.ndarray, tri: np.ndarray) -> np.ndarray:
        """Where [m] the ray from ``eye`` along ``unit`` meets the planes of triangles
        ``tri`` of the concatenation (which it hits, so it is not parallel to them).
        """
        normal = self._normal[tri]
        return np.einsum("ni,ni->n", normal, self._corner[tri] - eye) / (normal @ unit)

    def _segment_hits(self, eye, unit, length: float) -> tuple[np.ndarray, np.ndarray]:
        """Triangle backend: every hit of the ray within ``length`` [m] of ``eye``, from the
        parts whose boxes meet the segment: distances [m] and part indices, unsorted.
        """
        from trimesh.ray.ray_triangle import RayMeshIntersector

        assert self._tree is not None
        end = eye + length * unit
        dist, part = [], []
        for j in self._tree.query(np.minimum(eye, end), np.maximum(eye, end)):
            rays = self._part_rays.get(int(j))
            if rays is None:
                rays = self._part_rays[int(j)] = RayMeshIntersector(self.scene.parts[j].world_mesh)
            where, _, _ = rays.intersects_location(eye[None], unit[None], multiple_hits=True)
            dist.append((np.asarray(where, dtype=float).reshape(-1, 3) - eye) @ unit)
            part.append(np.full(len(where), int(j)))
        if not dist:
            return np.zeros(0), np.zeros(0, dtype=int)
        return np.concatenate(dist), np.concatenate(part)

    def hits(self, eye, direction) -> tuple[np.ndarray, np.ndarray]:
        """Every surface the ray from ``eye`` [m] along ``direction`` meets: distances along
        the unit direction [m] (sorted) and the index in ``scene.parts`` of each hit's part.
        """
        eye, direction = _point(eye, "eye"), _point(direction, "direction")
        norm = float(np.linalg.norm(direction))
        if norm < 1e-12:
            raise GeometryError("direction: must not be the zero vector")
        unit = direction / norm
        if self._tree is not None:
            # Past the scene's farthest corner there is nothing more to meet.
            far = np.maximum(
                np.abs(self._tree.bounds[:, 0] - eye), np.abs(self._tree.bounds[:, 1] - eye)
            )
            reach = float(np.linalg.norm(far, axis=1).max())
            dist, part = self._segment_hits(eye, unit, reach + 1.0)
        elif self._rays is not None:
            tri, _ = self._rays.intersects_id(eye[None, :], unit[None, :], multiple_hits=True)
            tri = np.asarray(tri, dtype=int)
            dist, part = self._along(eye, unit, tri), self.face_part[tri]
        else:
            return np.zeros(0), np.zeros(0, dtype=int)
        order = np.argsort(dist, kind="stable")
        return dist[order], part[order]

    def blocking(
        self, eye, target, ignore_parts: Iterable[str] = (), first: bool = False
    ) -> tuple[str, ...]:
        """The parts (``object.part``, nearest first, each once) that a hit strictly between
        ``eye`` and ``target`` [m] puts in the way, leaving out those in ``ignore_parts``
        (e.g. the target object's own parts, which would otherwise hide their far side);
        with ``first`` the nearest one alone.

        With Embree the ray is marched from hit to nearest hit and stops at the target, so
        the parts beyond it cost nothing; the triangle backend meets only the parts whose
        boxes the segment crosses.
        """
        eye, target = _point(eye, "eye"), _point(target, "target")
        skip = self._skipped(ignore_parts)
        length = float(np.linalg.norm(target - eye))
        if length <= 2 * SURFACE or not self.keys:
            return ()
        unit = (target - eye) / length
        if self._tree is not None:
            dist, part = self._segment_hits(eye, unit, length)
            order = np.argsort(dist, kind="stable")
            dist, part = dist[order], part[order]
            between = (dist > SURFACE) & (dist < length - SURFACE) & ~skip[part]
            found = [self.keys[k] for k in part[between]]
            return tuple(dict.fromkeys(found[:1] if first else found))
        assert self._rays is not None
        seen: dict[str, None] = {}
        along = 0.0  # where the current ray starts, along the segment [m]
        for _ in range(MAX_STEPS):
            tri, _ = self._rays.intersects_id(
                (eye + along * unit)[None, :], unit[None, :], multiple_hits=False
            )
            if len(tri) == 0:
                break
            dist = float(self._along(eye, unit, np.asarray(tri[:1], dtype=int))[0])
            if dist >= length - SURFACE:
                break
            part = int(self.face_part[int(tri[0])])
            if dist > SURFACE and not skip[part]:
                seen.setdefault(self.keys[part])
                if first:
                    break
            # Step past this surface: a hit at the ray's own origin would be met again.
            along = max(dist, along) + SURFACE
        return tuple(seen)

    def visible(self, eye, target, ignore_parts: Iterable[str] = ()) -> bool:
        """Whether nothing of the scene (but ``ignore_parts``) lies strictly between ``eye``
        and ``target`` [m]: a target on a face is visible from that face's side.
        """
        return not self.blocking(eye, target, ignore_parts, first=True)


__all__ = ["BACKENDS", "SURFACE", "SceneView", "in_view_cone", "ray_backend"]
