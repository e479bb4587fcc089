"""View cones and occlusion rays through the scene (paper §3.2, Table 5's ``within-view-of``)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh.ray

from posplan.world.distance import GeometryError
from posplan.world.scene import Scene, SceneObject, box, cylinder, paper_table_scene, sphere
from posplan.world.visibility import BACKENDS, SceneView, in_view_cone, ray_backend

EYE = np.array([0.0, 0.0, 1.6])


def backends() -> list[str]:
    return ["embree", "triangle"] if ray_backend() == "embree" else ["triangle"]


def board_scene(thickness: float = 0.002) -> Scene:
    """A vertical 2 mm board (0.5 m square) 1 m in front of the eye, facing it."""
    board = box("board", "plank", (thickness, 0.5, 0.5), (1.0, 0.0, 1.6))
    return Scene((SceneObject("board", (board,)),))


def test_the_backend_is_the_one_trimesh_finds() -> None:
    assert ray_backend() in BACKENDS
    assert (ray_backend() == "embree") == trimesh.ray.has_embree
    assert SceneView(board_scene()).backend == ray_backend()


# -- view cone -----------------------------------------------------------------------------


def test_a_target_ahead_is_in_the_cone_and_one_behind_is_not() -> None:
    assert in_view_cone(EYE, (1, 0, 0), (2.0, 0.5, 1.2), 30.0)
    assert not in_view_cone(EYE, (1, 0, 0), (-2.0, 0.0, 1.6), 60.0)
    # A cone wider than a half-space sees behind.
    assert in_view_cone(EYE, (1, 0, 0), (-2.0, 0.1, 1.6), 179.0)


def test_the_cones_boundary_is_inside() -> None:
    target = EYE + [1.0, 1.0, 0.0]  # 45° off the view direction
    assert in_view_cone(EYE, (2, 0, 0), target, 45.0)
    assert not in_view_cone(EYE, (2, 0, 0), target, 44.99)


def test_a_target_at_the_eye_is_in_view() -> None:
    assert in_view_cone(EYE, (0, 1, 0), EYE, 10.0)


def test_bad_cone_input_is_named() -> None:
    with pytest.raises(GeometryError, match="view_dir: must not be the zero vector"):
        in_view_cone(EYE, (0, 0, 0), (1, 0, 0), 30.0)
    with pytest.raises(GeometryError, match=r"half_angle_deg: must lie in \[0, 180\]"):
        in_view_cone(EYE, (1, 0, 0), (1, 0, 0), 200.0)
    with pytest.raises(GeometryError, match=r"target: must be a point \(x, y, z\)"):
        in_view_cone(EYE, (1, 0, 0), (1, 0), 30.0)
    with pytest.raises(GeometryError, match="eye: holds non-finite numbers"):
        in_view_cone((np.inf, 0, 0), (1, 0, 0), (1, 0, 0), 30.0)


# -- occlusion -----------------------------------------------------------------------------


@pytest.mark.parametrize("backend", backends())
def test_a_view_blocked_by_one_thin_board(backend: str) -> None:
    view = SceneView(board_scene(), backend)
    target = (2.0, 0.1, 1.5)
    assert not view.visible(EYE, target)
    assert view.blocking(EYE, target) == ("board.plank",)
    assert view.visible(EYE, target, ignore_parts=("board",))
    # Past the board's edge the view is free, and so is a target before the board.
    assert view.visible(EYE, (2.0, 0.6, 1.6))
    assert view.visible(EYE, (0.99, 0.0, 1.6))


@pytest.mark.parametrize("backend", backends())
def test_a_target_exactly_on_a_face_is_seen_from_that_side_only(backend: str) -> None:
    slab = box("slab", "body", (0.2, 0.5, 0.5), (1.0, 0.0, 1.6))
    view = SceneView(Scene((SceneObject("slab", (slab,)),)), backend)
    near_face, far_face = (0.9, 0.05, 1.55), (1.1, 0.05, 1.55)
    assert view.visible(EYE, near_face)
    assert not view.visible(EYE, far_face)  # the slab itself is in the way
    assert view.visible(EYE, far_face, ignore_parts=("slab",))
    assert view.visible((1.5, 0.0, 1.6), far_face)


@pytest.mark.parametrize("backend", backends())
def test_a_target_behind_the_viewer_is_not_hidden_by_a_wall_in_front(backend: str) -> None:
    view = SceneView(board_scene(thickness=0.1), backend)
    behind = (-2.0, 0.0, 1.6)
    assert view.visible(EYE, behind)  # the ray runs away from the wall
    assert not in_view_cone(EYE, (1, 0, 0), behind, 60.0)
    # Seen from behind the wall, the same wall hides the viewer.
    assert not view.visible((1.5, 0.0, 1.6), EYE)


@pytest.mark.parametrize("backend", backends())
@pytest.mark.parametrize("as_mesh", [False, True])
def test_the_block_under_the_table_is_hidden_by_the_top_from_above(
    as_mesh: bool, backend: str
) -> None:
    view = SceneView(paper_table_scene(as_mesh), backend)
    block = (1.0, 0.1, 0.03)
    top = "table.body" if as_mesh else "table.top"
    assert view.blocking(EYE, block, ignore_parts=("block",)) == (top,)
    # From low in front of the table's edge the block shows, but its own near face hides
    # its centre unless the block's parts are left out.
    low = (0.3, 0.0, 0.3)
    assert view.visible(low, block, ignore_parts=("block",))
    assert view.blocking(low, block) == ("block.body",)


@pytest.mark.parametrize("backend", backends())
def test_blocking_lists_every_part_in_the_way_nearest_first(backend: str) -> None:
    parts = (
        box("a", "p", (0.01, 1, 1), (1.0, 0, 1.6)),
        cylinder("b", "p", 0.1, 1.0, (2.0, 0, 1.6)),
        sphere("c", "p", 0.2, (3.0, 0, 1.6)),
        sphere("d", "p", 0.2, (5.0, 0, 1.6)),
    )
    view = SceneView(Scene(tuple(SceneObject(p.object, (p,)) for p in parts)), backend)
    assert view.blocking(EYE, (4.0, 0.0, 1.6)) == ("a.p", "b.p", "c.p")
    assert view.blocking(EYE, (4.0, 0.0, 1.6), first=True) == ("a.p",)
    dist, part = view.hits(EYE, (1, 0, 0))
    assert list(part[:2]) == [0, 0] and dist[0] == pytest.approx(0.995, abs=1e-5)
    assert list(dist) == sorted(dist) and len(dist) == 8


@pytest.mark.parametrize("backend", backends())
def test_an_empty_scene_hides_nothing(backend: str) -> None:
    view = SceneView(Scene(), backend)
    assert view.visible(EYE, (5.0, 0.0, 0.0))
    assert len(view.hits(EYE, (1.0, 0.0, 0.0))[0]) == 0


def test_bad_view_input_is_named() -> None:
    with pytest.raises(GeometryError, match="backend: expected 'auto', 'embree' or 'triangle'"):
        SceneView(board_scene(), "optix")
    view = SceneView(board_scene())
    with pytest.raises(GeometryError, match=r"ignore_parts: no object or part named 'bord'"):
        view.visible(EYE, (2, 0, 1.6), ignore_parts=("bord",))
    with pytest.raises(GeometryError, match="direction: must not be the zero vector"):
        view.hits(EYE, (0, 0, 0))
