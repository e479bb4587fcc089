"""Collision discovery from geometry alone: under the top, clear of the legs (paper §3.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from scipy.spatial import Delaunay

from posplan.world.discovery import DiscoveryError, discover
from posplan.world.regions import Box, HalfSpace, Region
from posplan.world.scene import Scene, SceneObject, box, mesh_part, paper_table_scene

BLOCK = (1.0, 0.1, 0.03)
LEGS = [(1.0 + sx * 0.55, sy * 0.35) for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1))]


def paper(as_mesh: bool, **kw):
    return discover(paper_table_scene(as_mesh), BLOCK, ignore=("block",), **kw)


def sorted_boxes(d) -> np.ndarray:
    boxes = np.array([[*k.lower, *k.upper] for k in d.keep_outs])
    return boxes[np.lexsort(boxes.T[::-1])]


def satisfied(region: Region, x) -> bool:
    x = np.asarray(x, dtype=float)
    if isinstance(region.shape, HalfSpace):
        inside = float(np.dot(region.shape.normal, x)) <= region.shape.offset
    else:
        inside = bool(np.all(x >= region.shape.lower) and np.all(x <= region.shape.upper))
    return inside == (region.keep == "inside")


def welded_table() -> trimesh.Trimesh:
    """The paper's table as one connected, watertight surface: the legs are open tubes whose
    top rims are holes in the top's underside, so no split can tell a leg from the top.
    """
    h, verts, faces = 0.03, [], []

    def add(x: float, y: float, z: float) -> int:
        verts.append((x, y, z))
        return len(verts) - 1

    outer = [(0.4, -0.4), (1.6, -0.4), (1.6, 0.4), (0.4, 0.4)]
    squares = [[(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)] for x, y in LEGS]
    flat = outer + [p for s in squares for p in s]
    under = [add(x, y, 0.71) for x, y in flat]
    over = [add(x, y, 0.75) for x, y in outer]
    for t in Delaunay(np.array(flat)).simplices:
        c = np.mean([flat[i] for i in t], axis=0)
        if not any(abs(c[0] - x) < h and abs(c[1] - y) < h for x, y in LEGS):
            faces.append([under[i] for i in t])
    faces += [[over[0], over[1], over[2]], [over[0], over[2], over[3]]]
    for a in range(4):
        b = (a + 1) % 4
        faces += [[under[a], under[b], over[b]], [under[a], over[b], over[a]]]
    for s, square in enumerate(squares):
        top = [under[4 + 4 * s + j] for j in range(4)]
        bottom = [add(x, y, 0.0) for x, y in square]
        for a in range(4):
            b = (a + 1) % 4
            faces += [[bottom[a], bottom[b], top[b]], [bottom[a], top[b], top[a]]]
        faces += [[bottom[0], bottom[2], bottom[1]], [bottom[0], bottom[3], bottom[2]]]
    return trimesh.Trimesh(np.array(verts, dtype=float), np.array(faces))


def with_block(table: SceneObject) -> Scene:
    block = SceneObject("block", (box("block", "body", (0.06, 0.06, 0.06), BLOCK),))
    return Scene((table, block))


# The paper's table and block -------------------------------------------------------------


def test_the_block_under_the_table_is_under_the_top_and_clear_of_four_legs() -> None:
    d = paper(False)
    assert d.ceiling is not None and d.ceiling.part == "table.top"
    assert d.ceiling.height == pytest.approx(0.71, abs=1e-6)
    assert d.floor is None and d.surrounding == ()
    assert sorted(k.key for k in d.keep_outs) == [f"table.leg{i}" for i in range(1, 5)]
    for k in d.keep_outs:
        (x0, y0, z0), (x1, y1, z1) = k.bounds
        assert (x1 - x0, y1 - y0) == pytest.approx((0.06, 0.06), abs=1e-6)
        assert (z0, z1) == pytest.approx((0.0, 0.71), abs=1e-4)
        assert any(math.hypot((x0 + x1) / 2 - x, (y0 + y1) / 2 - y) < 1e-6 for x, y in LEGS)


@pytest.mark.parametrize("table", ["fused", "welded"])
def test_a_table_made_of_one_mesh_gets_the_same_ceiling_and_keep_outs(table: str) -> None:
    boxes = paper(False)
    if table == "fused":
        meshes = paper(True)
    else:
        single = welded_table()
        assert len(single.split(only_watertight=False)) == 1
        scene = with_block(SceneObject("table", (mesh_part("table", "body", single),)))
        meshes = discover(scene, BLOCK, ignore=("block",))
    assert meshes.ceiling is not None and boxes.ceiling is not None
    assert meshes.ceiling.part == "table.body"
    assert abs(meshes.ceiling.height - boxes.ceiling.height) < 1e-3
    assert len(meshes.keep_outs) == len(boxes.keep_outs) == 4
    assert np.abs(sorted_boxes(meshes) - sorted_boxes(boxes)).max() < 0.01
    assert {k.key for k in meshes.keep_outs} == {f"table.body#{i}" for i in range(1, 5)}
    assert meshes.free == boxes.free
    assert len(meshes.constraints()) == len(boxes.constraints()) == 5


def test_the_open_sides_are_the_four_gaps_between_the_legs() -> None:
    d = paper(False)
    assert len(d.sectors) == 4
    for straight_out in (0.0, 90.0, 180.0, 270.0):
        assert d.is_free(straight_out)
        assert sum(s.contains(straight_out) for s in d.sectors) == 1
    for x, y in LEGS:
        towards_leg = math.degrees(math.atan2(y - BLOCK[1], x - BLOCK[0]))
        assert not d.is_free(towards_leg)
        assert not any(s.contains(towards_leg) for s in d.sectors)


def test_the_side_facing_the_agent_comes_first_when_preferred() -> None:
    towards_agent = np.array([0.0, 0.0]) - np.array(BLOCK[:2])
    best = paper(True, prefer=towards_agent).approach
    assert best is not None and best.contains(180.0)
    assert best.direction[0] < -0.95
    # without a preference the widest gap wins: +y, where the legs are nearer the block
    widest = paper(False).approach
    assert widest is not None and widest.contains(90.0)
    assert widest.width_deg == max(s.width_deg for s in paper(False).sectors)


def test_the_constraints_hold_at_the_goal_and_fail_inside_a_leg_or_on_the_top() -> None:
    regions = paper(False).constraints("left_hand")
    assert [r.name for r in regions][0] == "under table.top"
    assert {r.name for r in regions[1:]} == {f"clear of table.leg{i}" for i in range(1, 5)}
    assert all(r.point == "left_hand" for r in regions)
    assert all(satisfied(r, BLOCK) for r in regions)
    inside_leg = (LEGS[0][0], LEGS[0][1], 0.3)
    assert [r.name for r in regions if not satisfied(r, inside_leg)] == ["clear of table.leg1"]
    on_top = (1.0, 0.1, 0.8)
    assert [r.name for r in regions if not satisfied(r, on_top)] == ["under table.top"]


@pytest.mark.parametrize("margin", [0.0, 0.02, 0.1])
def test_the_margin_is_kept_below_the_ceiling_and_around_each_keep_out(margin: float) -> None:
    d = paper(False, margin=margin)
    ceiling = d.constraints()[0]
    assert isinstance(ceiling.shape, HalfSpace) and ceiling.keep == "inside"
    assert ceiling.shape.normal == (0.0, 0.0, 1.0)
    assert ceiling.shape.offset == pytest.approx(0.71 - margin, abs=1e-6)
    for k, r in zip(d.keep_outs, d.constraints()[1:], strict=True):
        assert isinstance(r.shape, Box) and r.keep == "outside"
        assert r.shape.lower == pytest.approx(np.array(k.bounds[0]) - margin)
        assert r.shape.upper == pytest.approx(np.array(k.bounds[1]) + margin)


def test_the_target_must_be_ignored_or_its_own_top_is_the_ceiling() -> None:
    d = discover(paper_table_scene(), BLOCK)
    assert d.ceiling is not None and d.ceiling.part == "block.body"
    assert d.ceiling.height == pytest.approx(0.06, abs=1e-6)
    by_key = discover(paper_table_scene(), BLOCK, ignore=("block.body",))
    assert by_key.ceiling == paper(False).ceiling


def test_a_far_radius_and_a_narrow_one_change_which_legs_are_beside() -> None:
    # the two legs on the far side of y = 0.1 are 0.67 m away horizontally, the near two 0.57
    assert len(paper(False, radius=0.6).keep_outs) == 2
    assert len(paper(False, radius=0.5).keep_outs) == 0


# Other scenes ----------------------------------------------------------------------------


def test_a_point_in_open_space_has_no_ceiling_no_keep_outs_and_every_side_free() -> None:
    d = discover(paper_table_scene(), (-2.0, 0.0, 1.0))
    assert d.ceiling is None and d.floor is None and d.keep_outs == ()
    assert all(d.free) and len(d.free) == 36
    assert len(d.sectors) == 1 and d.sectors[0].width_deg == 360.0
    assert d.constraints() == []
    empty = discover(Scene(), (0.0, 0.0, 0.0))
    assert empty.ceiling is None and all(empty.free)


def test_a_point_resting_on_the_top_has_it_as_floor_and_nothing_beside() -> None:
    d = discover(paper_table_scene(), (1.0, 0.0, 0.75))
    assert d.floor == pytest.approx(0.75, abs=1e-6)
    assert d.ceiling is None and d.keep_outs == () and all(d.free)
    under = discover(paper_table_scene(), (1.0, 0.0, 0.71), ignore=("block",))
    assert under.ceiling is not None and under.ceiling.height == pytest.approx(0.71, abs=1e-6)


@pytest.mark.parametrize("goal", [BLOCK, (1.0, 0.0, 0.75), (1.0, 0.0, 0.71)])
def test_the_plain_ray_caster_agrees_with_embree(goal, monkeypatch: pytest.MonkeyPatch) -> None:
    fast = discover(paper_table_scene(), goal, ignore=("block",))
    monkeypatch.setattr(trimesh.ray, "has_embree", False)
    plain = discover(paper_table_scene(), goal, ignore=("block",))
    assert plain.free == fast.free and plain.keep_outs == fast.keep_outs
    assert (plain.ceiling is None) == (fast.ceiling is None)
    if plain.ceiling is not None and fast.ceiling is not None:
        assert plain.ceiling.height == pytest.approx(fast.ceiling.height, abs=1e-5)
    assert (plain.floor is None) == (fast.floor is None)


def shelf_scene() -> Scene:
    wall = SceneObject("wall", (box("wall", "body", (0.1, 3.0, 2.0), (2.05, 0.0, 1.0)),))
    shelf = SceneObject("shelf", (box("shelf", "board", (0.4, 1.0, 0.03), (1.8, 0.0, 1.0)),))
    return Scene((wall, shelf))


def test_a_point_under_a_shelf_against_a_wall_has_one_closed_side() -> None:
    d = discover(shelf_scene(), (1.8, 0.0, 0.9))
    assert d.ceiling is not None and d.ceiling.part == "shelf.board"
    assert d.ceiling.height == pytest.approx(0.985, abs=1e-6)
    assert [k.key for k in d.keep_outs] == ["wall.body"]
    assert not d.is_free(0.0) and d.is_free(180.0)
    closed_runs = sum(1 for k in range(36) if not d.free[k] and d.free[k - 1])
    assert closed_runs == 1
    assert len(d.sectors) == 1
    only = d.sectors[0]
    assert abs(only.centre_deg - 180.0) <= 10.0 and 150.0 < only.width_deg < 240.0


def test_a_ring_around_the_point_is_named_as_surrounding_and_closes_every_side() -> None:
    ring = trimesh.creation.annulus(r_min=0.3, r_max=0.35, height=0.5)
    scene = Scene((SceneObject("ring", (mesh_part("ring", "body", ring, (2.0, 0.0, 0.25)),)),))
    d = discover(scene, (2.0, 0.0, 0.2))
    # no box around the ring leaves the point outside: it gives no constraint, but is named
    assert d.surrounding == ("ring.body",) and d.keep_outs == ()
    assert not any(d.free) and d.sectors == () and d.approach is None
    assert d.constraints() == []


def test_a_wider_corridor_closes_more_directions() -> None:
    narrow = sum(paper(False, clearance_radius=0.0).free)
    wide = sum(paper(False, clearance_radius=0.12).free)
    assert narrow > wide > 0


# Bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"ignore": ("blok",)},
            "discover: ignore names 'blok', which is neither an object nor "
            "a part of the scene (did you mean 'block'?)",
        ),
        (
            {"goal_point": (1.0, math.nan, 0.0)},
            "discover: goal_point must be three finite numbers [m], got (1.0, nan, 0.0)",
        ),
        (
            {"goal_point": (1.0, 2.0)},
            "discover: goal_point must be three finite numbers [m], got (1.0, 2.0)",
        ),
        (
            {"goal_point": "here"},
            "discover: goal_point must be three finite numbers [m], got 'here'",
        ),
        ({"margin": -0.1}, "discover: margin must be a finite number >= 0 [m], got -0.1"),
        ({"reach": math.inf}, "discover: reach must be a finite number >= 0 [m], got inf"),
        (
            {"step_deg": 7.0},
            "discover: step_deg must divide 360 and lie in (0, 180] [deg], got 7.0",
        ),
        (
            {"prefer": (0.0, 0.0, 1.0)},
            "discover: prefer must be a horizontal direction of 2 or "
            "3 finite numbers with a non-zero x or y, got (0.0, 0.0, 1.0)",
        ),
        (
            {"ray_heights": (0.0, math.nan)},
            "discover: ray_heights must be finite numbers [m], got (0.0, nan)",
        ),
    ],
)
def test_bad_input_is_named(kwargs: dict, message: str) -> None:
    args = {"goal_point": BLOCK, **kwargs}
    with pytest.raises(DiscoveryError) as info:
        discover(paper_table_scene(), **args)
    assert str(info.value) == message
    assert info.value.exit_code == 2
