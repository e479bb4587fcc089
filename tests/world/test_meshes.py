"""Mesh parts read from files: checked as written, capped, kept inside the allowed folders,
and simplified for the collision queries and the picture (``posplan.world.meshfile``,
``posplan.world.simplify``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers.tasks import error_of, write_task

from posplan.world.meshfile import SIMPLIFIED_FACES, announced_faces
from posplan.world.simplify import cluster_vertices
from posplan.world.taskfile import load_task

TASK = """
[task]
goal = "reach(agent, crate)"
[[object]]
name = "crate"
position = [2.0, 0.0, 0.0]
  [[object.part]]
  name = "body"
  mesh = "{file}"
"""


def mesh_task(folder: Path, file: str, extra: str = "") -> Path:
    return write_task(folder, TASK.format(file=file) + extra)


def tetrahedron_obj(first_vertex: str = "0 0 0") -> str:
    return f"v {first_vertex}\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def grid_slab(k: int) -> trimesh.Trimesh:
    """A closed slab 1.2 × 0.8 × 0.04 m of 4k² + 8k triangles, its top rippled by 1 mm."""
    top = trimesh.creation.box(extents=(1.2, 0.8, 0.04))
    mesh = top.subdivide_to_size(max(1.2, 0.8) / k, max_iter=12)
    ripple = 0.001 * np.sin(40 * mesh.vertices[:, 0]) * (mesh.vertices[:, 2] > 0.019)
    mesh.vertices[:, 2] += ripple
    return mesh


# -- read as written ------------------------------------------------------------------------


def test_non_finite_vertex_is_named_with_the_part(tmp_path):
    # trimesh's processing would drop the vertex and the three triangles that use it.
    (tmp_path / "crate.obj").write_text(tetrahedron_obj("nan 0 0"))
    path = mesh_task(tmp_path, "crate.obj")
    assert str(error_of(path)) == (
        f"{path}: object 'crate', part 'body': mesh 'crate.obj' has non-finite vertex "
        "coordinates (1 vertices; the first is vertex 1: nan, 0, 0)"
    )


def test_a_good_obj_loads_whole(tmp_path):
    (tmp_path / "crate.obj").write_text(tetrahedron_obj())
    part = load_task(mesh_task(tmp_path, "crate.obj")).scene.part("crate.body")
    assert len(part.mesh.faces) == 4 and part.file_faces == 4
    assert part.mesh.is_watertight


def test_an_obj_that_is_not_utf8_loads(tmp_path):
    # Exporters write comments in Latin-1; trimesh then guesses the encoding with
    # charset-normalizer, a declared dependency for that reason.
    text = "# Mod\u00e8le export\u00e9\n" + tetrahedron_obj()
    (tmp_path / "crate.obj").write_bytes(text.encode("latin-1"))
    part = load_task(mesh_task(tmp_path, "crate.obj")).scene.part("crate.body")
    assert len(part.mesh.faces) == 4


def test_mesh_that_is_not_a_regular_file(tmp_path):
    os.mkfifo(tmp_path / "crate.obj")  # a reader of a FIFO would wait for ever
    path = mesh_task(tmp_path, "crate.obj")
    assert str(error_of(path)) == (
        f"{path}: object 'crate', part 'body': mesh 'crate.obj': not a regular file; give "
        "the path of a mesh file"
    )


def test_mesh_larger_than_its_cap(tmp_path, monkeypatch):
    monkeypatch.setenv("POSPLAN_MAX_MESH_MB", "0.0001")
    (tmp_path / "crate.obj").write_text(tetrahedron_obj() + "# " + "x" * 200 + "\n")
    message = str(error_of(mesh_task(tmp_path, "crate.obj")))
    assert message.endswith(
        "mesh 'crate.obj': the mesh file is larger than 0.0 MB; set POSPLAN_MAX_MESH_MB "
        "(in MB) to raise the limit"
    )


def test_too_many_triangles_is_refused_before_parsing(tmp_path, monkeypatch):
    monkeypatch.setenv("POSPLAN_MAX_MESH_FACES", "3")
    (tmp_path / "crate.obj").write_text(tetrahedron_obj())
    path = mesh_task(tmp_path, "crate.obj")
    assert str(error_of(path)) == (
        f"{path}: object 'crate', part 'body': mesh 'crate.obj' has 4 triangles, more than "
        f"the 3 posplan reads; simplify it (posplan keeps {SIMPLIFIED_FACES:,} for planning "
        "anyway) or set POSPLAN_MAX_MESH_FACES to raise the limit"
    )


def test_announced_faces_of_the_usual_formats():
    box = trimesh.creation.box()
    assert announced_faces(tetrahedron_obj().encode(), "obj") == 4
    assert announced_faces(box.export(file_type="stl"), "stl") == 12
    assert announced_faces(box.export(file_type="stl_ascii").encode(), "stl") == 12
    assert announced_faces(box.export(file_type="ply"), "ply") == 12
    assert announced_faces(b"", "glb") is None


def test_a_mesh_scaled_past_100_m_is_named_with_a_hint(tmp_path):
    (tmp_path / "crate.obj").write_text(tetrahedron_obj())
    path = mesh_task(tmp_path, "crate.obj", "  scale = 1000\n")
    assert str(error_of(path)) == (
        f"{path}: object 'crate', part 'body': mesh 'crate.obj' is 1000 m across once scaled; "
        "a part is at most 100 m across (a file in millimetres needs scale = 0.001)"
    )


def test_a_face_naming_a_missing_vertex(tmp_path):
    (tmp_path / "crate.obj").write_text(tetrahedron_obj() + "f 1 2 9\n")
    path = mesh_task(tmp_path, "crate.obj")
    assert str(error_of(path)) == (
        f"{path}: object 'crate', part 'body': mesh 'crate.obj' cannot be read by trimesh: "
        "index 8 is out of bounds for axis 0 with size 4"
    )


# -- the allowed folders --------------------------------------------------------------------


def test_mesh_outside_the_task_folder_needs_path(tmp_path):
    outside = tmp_path / "shared"
    outside.mkdir()
    (outside / "crate.obj").write_text(tetrahedron_obj())
    task_dir = tmp_path / "task"
    task_dir.mkdir()
    path = mesh_task(task_dir, "../shared/crate.obj")
    assert str(error_of(path)) == (
        f"{path}: object 'crate', part 'body': mesh '../shared/crate.obj' is outside the "
        f"task's folder and the search path; pass its folder with --path {outside} to allow it"
    )
    assert error_of(path).field == "mesh"
    task = load_task(path, search_path=[outside])
    assert task.scene.part("crate.body").file_faces == 4
    assert task.search_path == (outside.resolve(),)


def test_absolute_mesh_path_outside(tmp_path):
    path = mesh_task(tmp_path, "/etc/hostname.obj")
    assert "is outside the task's folder" in str(error_of(path))


def test_link_out_of_the_folder_counts_as_outside(tmp_path):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "crate.obj").write_text(tetrahedron_obj())
    task_dir = tmp_path / "task"
    task_dir.mkdir()
    (task_dir / "crate.obj").symlink_to(outside / "crate.obj")
    assert "is outside the task's folder" in str(error_of(mesh_task(task_dir, "crate.obj")))


def test_mesh_in_a_subfolder_is_inside(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "crate.obj").write_text(tetrahedron_obj())
    assert load_task(mesh_task(tmp_path, "meshes/../meshes/crate.obj")).scene.parts


# -- simplification -------------------------------------------------------------------------


def test_a_large_mesh_is_simplified_keeping_its_box(tmp_path):
    big = grid_slab(120)
    assert len(big.faces) > 4 * SIMPLIFIED_FACES
    big.export(tmp_path / "crate.stl")
    part = load_task(mesh_task(tmp_path, "crate.stl")).scene.part("crate.body")
    assert part.file_faces == len(big.faces)
    assert 100 < len(part.mesh.faces) <= SIMPLIFIED_FACES
    np.testing.assert_allclose(part.mesh.bounds, big.bounds, atol=1e-9)


def test_cluster_vertices_keeps_original_vertices_and_the_bound():
    mesh = grid_slab(60)
    simple, moved = cluster_vertices(mesh, 800)
    assert len(simple.faces) <= 800
    assert 0 < moved < 0.5
    # Every vertex kept is one of the mesh's own, so the result lies on its surface.
    d = np.min(np.linalg.norm(simple.vertices[:, None] - mesh.vertices[None], axis=2), axis=1)
    assert d.max() < 1e-12
    # Every original vertex is within the returned distance of the simplified one of its cell.
    _, dist, _ = trimesh.proximity.closest_point(simple, mesh.vertices)
    assert dist.max() <= moved


def test_cluster_vertices_leaves_a_small_mesh_alone():
    box = trimesh.creation.box()
    assert cluster_vertices(box, 12) == (box, 0.0)


@pytest.mark.parametrize("faces", [4, 50])
def test_cluster_vertices_reaches_tiny_targets(faces):
    simple, _ = cluster_vertices(trimesh.creation.icosphere(subdivisions=4), faces)
    assert len(simple.faces) <= faces


# -- the picture ----------------------------------------------------------------------------


def test_picture_draws_a_mesh_part_as_one_collection(tmp_path, monkeypatch):
    from matplotlib.axes import Axes

    from posplan.world.picture import draw_scene

    # A rippled slab is not convex: each of its thousands of triangles is a polygon of its
    # shadow, which the picture once added as a patch of its own.
    mesh = grid_slab(20)
    assert not mesh.is_convex and 2000 < len(mesh.faces) <= SIMPLIFIED_FACES
    mesh.export(tmp_path / "crate.stl")
    task = load_task(mesh_task(tmp_path, "crate.stl"))
    added: list[object] = []
    original = Axes.add_patch
    monkeypatch.setattr(Axes, "add_patch", lambda ax, p: added.append(p) or original(ax, p))
    draw_scene(task, task.agent.standing_pose(), tmp_path / "scene.png", dpi=40)
    assert (tmp_path / "scene.png").stat().st_size > 0
    # The figure's capsules and marks are patches; the mesh's triangles are not.
    assert len(added) < 200
