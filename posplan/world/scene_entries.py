"""A task file's objects (DESIGN.md §9): the ``[[object]]`` entries and their
``[[object.part]]`` entries read into a :class:`~posplan.world.scene.Scene`.

Positions are metres, angles degrees (yaw about +z, a part's roll, pitch and yaw), sizes
metres; the scene holds 4 × 4 poses. Every mistake is one
:class:`~posplan.world.validation.TaskError` naming the object, the part and the field, e.g.
``object 'table', part 'leg1': cylinder.radius must be positive, got -0.03``. A mesh file must
lie in the reader's allowed folders (:attr:`SceneReader.roots`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from posplan.world.fields import ANGLE, COORDINATE, SCALE, SIZE, FieldReader, show
from posplan.world.scene import Part, Scene, SceneObject, pose_matrix

OBJECT_FIELDS = ("name", "kind", "movable", "position", "yaw", "part")
PART_FIELDS = ("name", "box", "cylinder", "sphere", "mesh", "scale", "at", "rpy")
SHAPE_FIELDS = {"cylinder": ("radius", "height"), "sphere": ("radius",)}


class SceneReader(FieldReader):
    """Reads the objects of a task file; ``roots`` are the folders its meshes may come from."""

    roots: list[Path]

    def scene(self, value: Any, agent: str) -> Scene:
        if isinstance(value, dict):
            raise self.fail(
                None, "object", "object must be an array of tables: write [[object]], not [object]"
            )
        if not isinstance(value, list):
            raise self.fail(None, "object", f"object must be an array of tables, got {show(value)}")
        seen: dict[str, int] = {}
        objects = []
        for i, raw in enumerate(value, 1):
            obj = self.object(raw, i)
            if obj.name == agent:
                raise self.fail(f"object #{i}", "name", f"name {obj.name!r} is the agent's name")
            if obj.name in seen:
                raise self.fail(
                    f"object #{i}",
                    "name",
                    f"name {obj.name!r} is already used by object #{seen[obj.name]}",
                )
            seen[obj.name] = i
            objects.append(obj)
        return Scene(tuple(objects))

    def object(self, raw: Any, i: int) -> SceneObject:
        named = isinstance(raw, dict) and isinstance(raw.get("name"), str)
        entry = f"object {raw['name']!r}" if named else f"object #{i}"
        raw = self.table(raw, entry, None, f"object #{i}")
        self.fields(raw, entry, OBJECT_FIELDS)
        if "name" not in raw:
            raise self.fail(entry, "name", "name is missing; every object needs a name")
        name = self.name(raw["name"], entry)
        kind = self.string(raw["kind"], entry, "kind") if "kind" in raw else None
        movable = raw.get("movable", True)
        if not isinstance(movable, bool):
            raise self.fail(entry, "movable", f"movable must be true or false, got {show(movable)}")
        at = raw.get("position", [0.0, 0.0, 0.0])
        position = self.vector(at, entry, "position", 3, "[m]", within=COORDINATE)
        yaw = self.number(raw.get("yaw", 0.0), entry, "yaw", "[deg]", within=ANGLE)
        pose = pose_matrix(position, (0.0, 0.0, yaw))
        specs = raw.get("part", [])
        if not isinstance(specs, list):
            raise self.fail(entry, "part", "part must be an array of tables: write [[object.part]]")
        if not specs:
            raise self.fail(entry, "part", "has no parts; add [[object.part]] entries")
        parts: list[Part] = []
        for j, spec in enumerate(specs, 1):
            part = self.part(spec, name, j, pose)
            first = next((k for k, p in enumerate(parts, 1) if p.name == part.name), None)
            if first is not None:
                raise self.fail(
                    f"{entry}, part #{j}",
                    "name",
                    f"name {part.name!r} is already used by part #{first}",
                )
            parts.append(part)
        return SceneObject(name, tuple(parts), pose, kind, movable)

    def part(self, raw: Any, obj: str, j: int, object_pose: np.ndarray) -> Part:
        named = isinstance(raw, dict) and isinstance(raw.get("name"), str)
        entry = f"object {obj!r}, part {raw['name']!r}" if named else f"object {obj!r}, part #{j}"
        raw = self.table(raw, entry, None, f"part #{j}")
        self.fields(raw, entry, PART_FIELDS)
        if "name" not in raw:
            raise self.fail(entry, "name", "name is missing; every part needs a name")
        name = self.name(raw["name"], entry)
        shapes = [k for k in ("box", "cylinder", "sphere", "mesh") if k in raw]
        if not shapes:
            raise self.fail(entry, None, "no shape; give one of box, cylinder, sphere or mesh")
        if len(shapes) > 1:
            raise self.fail(
                entry,
                shapes[1],
                f"two shapes ({shapes[0]} and {shapes[1]}); "
                "a part has one, make another part for the other",
            )
        kind = shapes[0]
        if "scale" in raw and kind != "mesh":
            raise self.fail(entry, "scale", "scale applies to a mesh part only")
        at = self.vector(raw.get("at", [0.0, 0.0, 0.0]), entry, "at", 3, "[m]", within=COORDINATE)
        rpy = self.vector(raw.get("rpy", [0.0, 0.0, 0.0]), entry, "rpy", 3, "[deg]", within=ANGLE)
        pose = object_pose @ pose_matrix(at, rpy)
        where = f"{self.path}: {entry}"
        mesh, file_faces = None, 0
        if kind == "box":
            size = self.vector(raw["box"], entry, "box", 3, "[m]", positive=True, within=SIZE)
        elif kind == "mesh":
            size = ()
            file = self.string(raw["mesh"], entry, "mesh")
            read = self.mesh(file, entry, self.scale(raw, entry), self.roots)
            mesh, file_faces = read.mesh, read.file_faces
        else:
            spec = self.table(raw[kind], entry, kind, kind, _EXAMPLE[kind])
            self.fields(spec, entry, SHAPE_FIELDS[kind], prefix=f"{kind}.")
            size = tuple(self.shape_size(spec, entry, kind, f) for f in SHAPE_FIELDS[kind])
        part = Part(obj, name, kind, size, pose, mesh, where, file_faces)
        self.within_world(part, entry)
        return part

    def within_world(self, part: Part, entry: str) -> None:
        """The part lies within :data:`COORDINATE` of the origin on every axis [m]."""
        lo, hi = part.bounds
        limit = COORDINATE[1]
        far = max(abs(float(lo.min())), abs(float(hi.max())))
        if not far <= limit:
            message = f"reaches {far:.6g} m from the origin; the scene must lie within "
            raise self.fail(entry, None, message + f"±{limit:g} m on every axis")

    def shape_size(self, spec: dict[str, Any], entry: str, kind: str, field: str) -> float:
        if field not in spec:
            raise self.fail(
                entry,
                f"{kind}.{field}",
                f"{kind}.{field} is missing; write e.g. {kind} = {_EXAMPLE[kind]}",
            )
        name = f"{kind}.{field}"
        return self.number(spec[field], entry, name, "[m]", positive=True, within=SIZE)

    def scale(self, raw: dict[str, Any], entry: str) -> tuple[float, float, float]:
        value = raw.get("scale", 1.0)
        if isinstance(value, list):
            return self.vector(value, entry, "scale", 3, positive=True, within=SCALE)  # type: ignore[return-value]
        s = self.number(value, entry, "scale", positive=True, within=SCALE)
        return (s, s, s)


_EXAMPLE = {"cylinder": "{ radius = 0.03, height = 0.71 }", "sphere": "{ radius = 0.1 }"}
