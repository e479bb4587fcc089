"""The scene: objects made of named parts, each a shape with a pose (DESIGN.md §9; paper §3.2).

Units are metres, z is up, right-handed. A :class:`Part` is a box (full extents), a cylinder
(radius and height, axis along its frame's z), a sphere (radius) or a triangle mesh (any
format trimesh reads), placed by a 4 × 4 world transform. A :class:`SceneObject` groups the
parts of one thing ("table": top and legs); a :class:`Scene` is every object. Nothing here
knows what a table is: the relations, the collision queries and collision discovery work on
the parts' geometry alone.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import trimesh

from posplan.errors import PosplanError, close_names

SHAPES = ("box", "cylinder", "sphere", "mesh")


class GeometryError(PosplanError):
    """Bad input to a geometric query: an unknown part, arrays of the wrong shape,
    non-finite numbers.
    """


@dataclass(frozen=True, eq=False)
class Part:
    """One rigid piece of an object.

    ``kind`` is one of :data:`SHAPES`; ``size`` holds the box's full extents ``(x, y, z)``,
    the cylinder's ``(radius, height)`` or the sphere's ``(radius,)`` [m] (empty for a mesh);
    ``mesh`` is the mesh in the part's own frame (already scaled) for ``kind == "mesh"``;
    ``pose`` is the part frame's world transform (4 × 4, rotation and translation [m]).
    ``object`` names the object it belongs to; ``where`` says where it was written (for
    messages: ``"task.toml: object 'table', part 'top'"``). ``file_faces`` is the number of
    triangles in a mesh part's file: ``mesh`` holds fewer when the file had more than
    :data:`posplan.world.meshfile.SIMPLIFIED_FACES` (0 for the other shapes).
    """

    object: str
    name: str
    kind: str
    size: tuple[float, ...]
    pose: np.ndarray
    mesh: trimesh.Trimesh | None = None
    where: str = ""
    file_faces: int = 0

    @property
    def key(self) -> str:
        """``object.part``, the part's name in the scene."""
        return f"{self.object}.{self.name}"

    @cached_property
    def world_mesh(self) -> trimesh.Trimesh:
        """The part as a triangle mesh in world coordinates (cylinders and spheres are
        tessellated finely enough for rendering and ray casting; distances use the exact
        shapes).
        """
        if self.kind == "box":
            local = trimesh.creation.box(extents=self.size)
        elif self.kind == "cylinder":
            local = trimesh.creation.cylinder(radius=self.size[0], height=self.size[1], sections=48)
        elif self.kind == "sphere":
            local = trimesh.creation.icosphere(subdivisions=3, radius=self.size[0])
        else:
            assert self.mesh is not None
            local = self.mesh.copy()
        local.apply_transform(self.pose)
        return local

    @cached_property
    def bounds(self) -> np.ndarray:
        """The world-axis-aligned bounding box, ``[[x, y, z]_min, [x, y, z]_max]`` [m]."""
        if self.kind == "box":
            half = np.asarray(self.size) / 2.0
            corners = (
                np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
                * half
            )
            world = corners @ self.pose[:3, :3].T + self.pose[:3, 3]
            return np.array([world.min(axis=0), world.max(axis=0)])
        centre = self.pose[:3, 3]
        if self.kind == "sphere":
            return np.array([centre - self.size[0], centre + self.size[0]])
        if self.kind == "cylinder":
            # Along world axis i the cylinder reaches h/2 |a_i| + r √(1 − a_i²) from its
            # centre, a being its axis (no need to tessellate it for its box).
            radius, height = self.size
            axis = self.pose[:3, 2]
            reach = height / 2.0 * np.abs(axis) + radius * np.sqrt(np.clip(1.0 - axis**2, 0, 1))
            return np.array([centre - reach, centre + reach])
        return np.asarray(self.world_mesh.bounds, dtype=float)

    def holds(self, point: np.ndarray) -> bool:
        """Whether ``point`` [m] lies in the part: inside its box, and inside its surface
        when that surface is closed (a mesh that is not watertight is judged by its box).
        """
        lo, hi = self.bounds
        if not np.all((lo - 1e-6 <= point) & (point <= hi + 1e-6)):
            return False
        mesh = self.world_mesh
        return bool(mesh.contains(point[None, :])[0]) if mesh.is_watertight else True

    @cached_property
    def box_volume(self) -> float:
        """The volume of :attr:`bounds` [m³]: how much room the part takes, roughly."""
        return float(np.prod(self.bounds[1] - self.bounds[0]))


@dataclass(frozen=True, eq=False)
class SceneObject:
    """A named thing made of parts, with its frame's world transform.

    ``kind`` is a free label from the task file ("furniture", "tool"; ``None`` when not
    given); ``movable`` says the object may be picked up or pushed (the default), as
    opposed to fixed furniture (``movable = false`` in the task file).
    """

    name: str
    parts: tuple[Part, ...]
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    kind: str | None = None
    movable: bool = True

    @cached_property
    def bounds(self) -> np.ndarray:
        boxes = np.array([p.bounds for p in self.parts])
        return np.array([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])

    @property
    def centre(self) -> np.ndarray:
        """The centre of the bounding box [m]: an object's default goal position (§9)."""
        return self.bounds.mean(axis=0)


@dataclass(frozen=True, eq=False)
class Scene:
    """Every object of a task, looked up by name."""

    objects: tuple[SceneObject, ...] = ()

    @cached_property
    def parts(self) -> tuple[Part, ...]:
        return tuple(p for o in self.objects for p in o.parts)

    def object(self, name: str) -> SceneObject | None:
        return next((o for o in self.objects if o.name == name), None)

    def part(self, key: str) -> Part | None:
        """A part by ``object.part``."""
        return next((p for p in self.parts if p.key == key), None)

    @cached_property
    def part_indices(self) -> dict[str, list[int]]:
        """Object names and part keys → the indices of their parts in :attr:`parts`."""
        out: dict[str, list[int]] = {o.name: [] for o in self.objects}
        for i, p in enumerate(self.parts):
            out.setdefault(p.object, []).append(i)
            out.setdefault(p.key, []).append(i)
        return out

    def part_mask(self, names: str | Iterable[str], field: str = "ignore") -> np.ndarray:
        """A mask over :attr:`parts` of those ``names`` name (object names or part keys);
        an unknown name is a :class:`GeometryError`, about ``field``, listing the closest.
        """
        mask = np.zeros(len(self.parts), dtype=bool)
        for name in [names] if isinstance(names, str) else names:
            hits = self.part_indices.get(name)
            if hits is None:
                close = close_names(str(name), self.part_indices, n=3)
                hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
                raise GeometryError(f"{field}: no object or part named {name!r}{hint}")
            mask[hits] = True
        return mask


def pose_matrix(
    position: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> np.ndarray:
    """A 4 × 4 transform from a position [m] and roll, pitch, yaw [deg]: R = R_z(y) R_y(p)
    R_x(r), the same convention as the figure's pelvis.
    """
    r, p, y = np.radians(rpy_deg)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    m = np.eye(4)
    m[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    m[:3, 3] = position
    return m


def box(
    obj: str,
    name: str,
    extents: tuple[float, float, float],
    at: tuple[float, float, float],
    rpy_deg: tuple[float, float, float] = (0, 0, 0),
) -> Part:
    """A box part (for building scenes in code and tests)."""
    return Part(obj, name, "box", tuple(map(float, extents)), pose_matrix(at, rpy_deg))


def cylinder(
    obj: str,
    name: str,
    radius: float,
    height: float,
    at: tuple[float, float, float],
    rpy_deg: tuple[float, float, float] = (0, 0, 0),
) -> Part:
    """A cylinder part, its axis along its frame's z."""
    return Part(obj, name, "cylinder", (float(radius), float(height)), pose_matrix(at, rpy_deg))


def sphere(obj: str, name: str, radius: float, at: tuple[float, float, float]) -> Part:
    """A sphere part."""
    return Part(obj, name, "sphere", (float(radius),), pose_matrix(at))


def mesh_part(
    obj: str,
    name: str,
    mesh: trimesh.Trimesh,
    at: tuple[float, float, float] = (0, 0, 0),
    rpy_deg: tuple[float, float, float] = (0, 0, 0),
) -> Part:
    """A mesh part (the mesh in the part's frame)."""
    return Part(obj, name, "mesh", (), pose_matrix(at, rpy_deg), mesh)


def paper_table_scene(as_mesh: bool = False) -> Scene:
    """The paper's scene (figure 1): a table 1 m in front of the origin and a small block on
    the floor under it. With ``as_mesh`` the table is one mesh (its five boxes fused), so
    that nothing but geometry tells its top from its legs.
    """
    top = box("table", "top", (1.2, 0.8, 0.04), (1.0, 0.0, 0.73))
    legs = [
        box("table", f"leg{i}", (0.06, 0.06, 0.71), (1.0 + sx * 0.55, sy * 0.35, 0.355))
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1)), 1)
    ]
    if as_mesh:
        fused = trimesh.util.concatenate([p.world_mesh for p in (top, *legs)])
        table = SceneObject("table", (mesh_part("table", "body", fused),), movable=False)
    else:
        table = SceneObject("table", (top, *legs), movable=False)
    block = SceneObject("block", (box("block", "body", (0.06, 0.06, 0.06), (1.0, 0.1, 0.03)),))
    return Scene((table, block))
