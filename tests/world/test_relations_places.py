"""Where one thing is relative to another (paper Table 5, §3.2), as the planner's world
answers it on hand-built scenes: under and on top of (a table of boxes and the same table as
one mesh alike), in front of, left of and right of, for points, parts and objects.
"""

from __future__ import annotations

import pytest
from helpers.relations import holds, part, pos, world

from posplan.compiler.terms import Var
from posplan.world.scene import Scene, SceneObject, box, cylinder, paper_table_scene

# --- under, on top ------------------------------------------------------------------------


@pytest.mark.parametrize("as_mesh", [False, True])
def test_under_the_table_and_beside_it(rel, as_mesh):
    w = world(paper_table_scene(as_mesh))
    assert holds(rel.under(w, "block", "table"))
    assert not holds(rel.under(w, pos(1.0, 0.5, 0.03), "table"))  # beside the top
    assert holds(rel.under(w, pos(1.0, 0.0, 0.71), "table"))  # on the underside
    assert not holds(rel.under(w, pos(1.0, 0.0, 0.75), "table"))  # on the top face
    assert not holds(rel.under(w, pos(1.0, 0.0, 0.73), "table"))  # inside the top
    # Asked what is under the table: the block, and not the table itself.
    assert rel.under(w, Var(0), "table") == [("block", "table")]
    assert rel.under(w, "block", Var(0)) == [("block", "table")]


def test_a_point_under_the_very_edge_of_a_box_is_under(rel):
    w = world()
    assert holds(rel.under(w, pos(1.6, 0.0, 0.2), "table"))
    assert not holds(rel.under(w, pos(1.6001, 0.0, 0.2), "table"))


def test_under_a_rotated_box_and_a_tilted_cylinder(rel):
    board = box("shelf", "board", (1.0, 0.2, 0.02), (0.0, 2.0, 1.0), rpy_deg=(0, 0, 90))
    pipe = cylinder("pipe", "body", 0.05, 2.0, (2.0, 0.0, 1.5), rpy_deg=(0, 90, 0))
    w = world(Scene((SceneObject("shelf", (board,)), SceneObject("pipe", (pipe,)))))
    assert holds(rel.under(w, pos(0.0, 2.45, 0.5), "shelf"))  # along its turned length
    assert not holds(rel.under(w, pos(0.3, 2.0, 0.5), "shelf"))  # beyond its turned width
    assert holds(rel.under(w, pos(2.5, 0.0, 1.0), "pipe"))
    assert not holds(rel.under(w, pos(2.5, 0.2, 1.0), "pipe"))


@pytest.mark.parametrize("as_mesh", [False, True])
def test_on_top_of_the_table(rel, as_mesh):
    scene = paper_table_scene(as_mesh)
    cup = SceneObject("cup", (cylinder("cup", "body", 0.04, 0.1, (0.8, 0.2, 0.8)),))
    w = world(Scene((*scene.objects, cup)))
    assert holds(rel.on_top_of(w, pos(1.0, 0.0, 0.75), "table"))  # on the face
    assert not holds(rel.on_top_of(w, pos(1.0, 0.0, 0.80), "table"))  # 5 cm above it
    assert holds(rel.on_top_of(w, "cup", "table"))
    assert not holds(rel.on_top_of(w, "block", "table"))  # on the floor under it
    assert rel.on_top_of(w, Var(0), "table") == [("cup", "table")]


# --- in front, left, right ----------------------------------------------------------------


def test_in_front_of_the_agent_and_of_the_table_as_the_agent_sees_it(rel):
    w = world()
    assert holds(rel.in_front_of(w, pos(0.3, 0.0, 1.0), "ag"))
    assert not holds(rel.in_front_of(w, pos(-0.3, 0.0, 1.0), "ag"))  # behind
    assert not holds(rel.in_front_of(w, pos(0.0, 1.0, 1.0), "ag"))  # on the frontal plane
    # The table's front is the side the agent sees: between it and the table.
    assert holds(rel.in_front_of(w, pos(0.3, 0.0, 1.0), "table"))
    assert not holds(rel.in_front_of(w, pos(0.4, 0.0, 1.0), "table"))  # on its near face
    assert not holds(rel.in_front_of(w, "block", "table"))  # under it
    assert holds(rel.in_front_of(w, part("head"), "table"))
    behind = world(at=(2.5, 0.0), facing=180.0)
    assert holds(rel.in_front_of(behind, pos(1.7, 0.0, 1.0), "table"))
    assert not holds(rel.in_front_of(behind, pos(0.3, 0.0, 1.0), "table"))


@pytest.mark.parametrize(
    ("facing", "left", "right"),
    [
        (0.0, (0.0, 1.0, 1.0), (0.0, -1.0, 1.0)),  # facing +x, +y is on the left
        (180.0, (0.0, -1.0, 1.0), (0.0, 1.0, 1.0)),  # facing −x, +y is on the right
    ],
)
def test_left_and_right_of_the_agent_follow_its_facing(rel, facing, left, right):
    w = world(facing=facing)
    assert holds(rel.left_of(w, pos(*left), "ag"))
    assert not holds(rel.right_of(w, pos(*left), "ag"))
    assert holds(rel.right_of(w, pos(*right), "ag"))
    assert not holds(rel.left_of(w, pos(*right), "ag"))
    ahead = pos(2.0 if facing == 0.0 else -2.0, 0.0, 1.0)
    assert not holds(rel.left_of(w, ahead, "ag")) and not holds(rel.right_of(w, ahead, "ag"))


def test_left_and_right_of_an_object_are_the_agents_as_it_looks_at_it(rel):
    front, back = world(), world(at=(2.5, 0.0), facing=180.0)
    assert holds(rel.left_of(front, pos(1.0, 0.7, 1.0), "table"))
    assert holds(rel.right_of(back, pos(1.0, 0.7, 1.0), "table"))
    assert not holds(rel.left_of(front, pos(1.0, 0.3, 1.0), "table"))  # over the top
    assert not holds(rel.left_of(front, "table", "table"))
