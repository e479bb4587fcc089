"""The geometric checks of a task file: the agent's standing footprint against the parts,
and objects that touch (allowed) or interpenetrate (not), for boxes, cylinders, spheres and
meshes, convex or not.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from posplan.world.scene import (
    Scene,
    SceneObject,
    box,
    cylinder,
    mesh_part,
    paper_table_scene,
    sphere,
)
from posplan.world.validation import agent_conflict, first_overlap, footprint_gap


def post(x: float, y: float, radius: float = 0.1) -> Scene:
    return Scene((SceneObject("post", (cylinder("post", "body", radius, 1.0, (x, y, 0.5)),)),))


def test_footprint_gap_is_the_horizontal_distance():
    assert footprint_gap(post(0.3, 0.0).parts[0], (0.0, 0.0), 1.75) == pytest.approx(0.2)
    assert footprint_gap(post(0.0, -0.3).parts[0], (0.0, 0.0), 1.75) == pytest.approx(0.2)
    assert footprint_gap(post(0.36, 0.0).parts[0], (0.0, 0.0), 1.75) is None  # 0.26 m away
    assert agent_conflict(post(0.36, 0.0), (0.0, 0.0), 1.75) is None
    part, gap = agent_conflict(post(1.3, 2.0), (1.0, 2.0), 1.75)
    assert part.key == "post.body" and gap == pytest.approx(0.2)


def test_footprint_ignores_the_floor_and_what_is_above_the_head():
    floor = box("floor", "slab", (4.0, 4.0, 0.1), (0.0, 0.0, -0.05))
    lamp = box("lamp", "shade", (0.3, 0.3, 0.2), (0.0, 0.0, 1.9))  # above a 1.75 m agent
    assert footprint_gap(floor, (0.0, 0.0), 1.75) is None
    assert footprint_gap(lamp, (0.0, 0.0), 1.75) is None
    assert footprint_gap(lamp, (0.0, 0.0), 1.95) == 0.0


def test_footprint_inside_a_solid_whose_faces_are_far():
    # Only the walls of this block cross the agent's height, 2 m away: the point test finds it.
    block = box("rock", "body", (4.0, 4.0, 4.0), (0.0, 0.0, 1.0))
    assert footprint_gap(block, (0.0, 0.0), 1.75) == 0.0
    fused = mesh_part("rock", "body", block.world_mesh)
    assert footprint_gap(fused, (0.0, 0.0), 1.75) == 0.0


def block_at(z: float, kind: str = "box") -> SceneObject:
    if kind == "box":
        part = box("block", "body", (0.06, 0.06, 0.06), (1.0, 0.1, z + 0.03))
    else:
        mesh = trimesh.creation.box(extents=(0.06, 0.06, 0.06))
        part = mesh_part("block", "body", mesh, (1.0, 0.1, z + 0.03))
    return SceneObject("block", (part,))


@pytest.mark.parametrize("as_mesh", [False, True])
@pytest.mark.parametrize("kind", ["box", "mesh"])
def test_touching_is_allowed_overlap_is_not(as_mesh, kind):
    table = paper_table_scene(as_mesh).objects[0]
    for sunk, expected in (
        (0.0, None),
        (0.0009, None),
        (-0.01, None),
        (0.0011, 0.0011),
        (0.005, 0.005),
    ):
        found = first_overlap(Scene((table, block_at(0.75 - sunk, kind))))
        if expected is None:
            assert found is None, sunk
        else:
            a, b, depth = found
            assert (a.object, b.object) == ("table", "block")
            assert depth == pytest.approx(expected, abs=1e-6)


def test_parts_of_one_object_may_overlap():
    legs_into_top = SceneObject(
        "table",
        (
            box("table", "top", (1.0, 1.0, 0.1), (0, 0, 0.7)),
            box("table", "leg", (0.1, 0.1, 0.8), (0, 0, 0.4)),
        ),
    )
    assert first_overlap(Scene((legs_into_top,))) is None


def test_a_rod_through_a_board_crosses_without_a_vertex_inside():
    board = SceneObject("board", (box("board", "body", (1.0, 1.0, 0.02), (0, 0, 1.0)),))
    rod = SceneObject("rod", (cylinder("rod", "body", 0.01, 1.0, (0, 0, 1.0), (90, 0, 0)),))
    found = first_overlap(Scene((board, rod)))
    assert found is not None and found[2] == pytest.approx(0.02, abs=1e-4)  # the rod's diameter
    ball = SceneObject("ball", (sphere("ball", "body", 0.1, (0, 0, 1.11)),))  # resting on it
    assert first_overlap(Scene((board, ball))) is None


def u_shape() -> trimesh.Trimesh:
    """A U, 0.3 m tall: two arms (x 0–0.1 and 0.3–0.4) joined at y 0–0.1; not convex."""
    outline = [
        (0, 0),
        (0.4, 0),
        (0.4, 0.5),
        (0.3, 0.5),
        (0.3, 0.1),
        (0.1, 0.1),
        (0.1, 0.5),
        (0, 0.5),
    ]
    faces = [(0, 1, 4), (1, 2, 4), (2, 3, 4), (0, 4, 5), (0, 5, 6), (0, 6, 7)]
    mesh = trimesh.creation.extrude_triangulation(np.array(outline, float), np.array(faces), 0.3)
    assert mesh.is_watertight and not mesh.is_convex
    return mesh


def test_non_convex_mesh_keeps_its_notch_free():
    u = SceneObject("u", (mesh_part("u", "body", u_shape()),))
    inside_notch = SceneObject("cube", (box("cube", "body", (0.2, 0.2, 0.2), (0.2, 0.3, 0.1)),))
    assert first_overlap(Scene((u, inside_notch))) is None
    into_arm = SceneObject("cube", (box("cube", "body", (0.2, 0.2, 0.2), (0.19, 0.3, 0.1)),))
    found = first_overlap(Scene((u, into_arm)))
    assert found is not None and found[2] == pytest.approx(0.01, abs=2e-3)


def test_cylinder_and_sphere_boxes_are_exact_without_their_meshes() -> None:
    import numpy as np

    from posplan.world.scene import cylinder, sphere

    for rpy in [(0, 0, 0), (90, 0, 0), (30, 40, 10)]:
        part = cylinder("o", "c", 0.1, 0.5, (1.0, 2.0, 3.0), rpy)
        # The tessellated mesh lies inside the exact box and touches it within a facet.
        mesh_box = np.asarray(part.world_mesh.bounds)
        assert np.all(mesh_box[0] >= part.bounds[0] - 1e-9)
        assert np.all(mesh_box[1] <= part.bounds[1] + 1e-9)
        assert np.allclose(mesh_box, part.bounds, atol=0.1 * (1 - np.cos(np.pi / 48)) + 1e-9)
    ball = sphere("o", "s", 0.2, (0.0, 0.0, 1.0))
    assert np.allclose(ball.bounds, [[-0.2, -0.2, 0.8], [0.2, 0.2, 1.2]])
