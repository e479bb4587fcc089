"""The broad phase, the figure's clearance and collision-free test, and the scene's distance
field in a real placement problem (paper §3.2, Table 5's ``collision-free``).
"""

from __future__ import annotations

from math import radians

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.body.control import head_radius_of
from posplan.body.geometry import capsules, world_capsules
from posplan.solvers.checks import call_distance
from posplan.solvers.goals import Balance, Clearance, FeetFixed, JointLimits, PointGoal
from posplan.solvers.problem import placement_problem
from posplan.solvers.scipy_ik import ScipyIK
from posplan.world.broadphase import NearbyPairs, PartTree
from posplan.world.collision import SceneGeometry
from posplan.world.distance import GeometryError, capsule_part
from posplan.world.grasp import grasp_contact
from posplan.world.scene import Scene, SceneObject, box, cylinder, paper_table_scene, sphere

BODY = build_body()
NEUTRAL = Pose(BODY, BODY.neutral())


def posed(**values: float) -> Pose:
    """The neutral posture with some parameters set (angles in [deg], Hips.x/y/z in [m])."""
    q = BODY.neutral()
    for name, value in values.items():
        name = name.replace("__", ".")
        q[BODY.param_index[name]] = value if name[-2:] in (".x", ".y", ".z") else radians(value)
    return Pose(BODY, q)


def clutter(count: int, seed: int = 1) -> Scene:
    """``count`` random boxes, cylinders and spheres in a 4 m cube, one object each."""
    rng = np.random.default_rng(seed)
    objects = []
    for i in range(count):
        at = tuple(rng.uniform(-2.0, 2.0, 3))
        kind = i % 3
        if kind == 0:
            part = box(
                f"o{i}", "p", tuple(rng.uniform(0.05, 0.5, 3)), at, tuple(rng.uniform(-180, 180, 3))
            )
        elif kind == 1:
            part = cylinder(
                f"o{i}",
                "p",
                rng.uniform(0.03, 0.3),
                rng.uniform(0.05, 0.6),
                at,
                tuple(rng.uniform(-180, 180, 3)),
            )
        else:
            part = sphere(f"o{i}", "p", rng.uniform(0.03, 0.3), at)
        objects.append(SceneObject(f"o{i}", (part,)))
    return Scene(tuple(objects))


# -- the broad phase -----------------------------------------------------------------------


@pytest.mark.parametrize("backend", ["rtree", "numpy"])
def test_the_tree_finds_exactly_the_overlapping_boxes(backend: str) -> None:
    rng = np.random.default_rng(4)
    lo = rng.uniform(-5, 5, (500, 3))
    bounds = np.stack([lo, lo + rng.uniform(0.01, 1.0, (500, 3))], axis=1)
    tree = PartTree(bounds, backend)
    assert tree.backend == backend
    qlo = rng.uniform(-5, 5, (50, 3))
    qhi = qlo + rng.uniform(0.0, 2.0, (50, 3))
    query, part = tree.pairs(qlo, qhi)
    got = set(zip(query.tolist(), part.tolist()))
    overlap = np.all((qlo[:, None] <= bounds[None, :, 1]) & (qhi[:, None] >= bounds[None, :, 0]), 2)
    assert got == set(zip(*map(np.ndarray.tolist, np.nonzero(overlap))))
    assert len(got) > 50


@pytest.mark.parametrize("backend", ["rtree", "numpy"])
def test_remembered_candidates_give_the_trees_own_pairs_in_its_order(backend: str) -> None:
    rng = np.random.default_rng(6)
    lo = rng.uniform(-3, 3, (400, 3))
    bounds = np.stack([lo, lo + rng.uniform(0.01, 0.8, (400, 3))], axis=1)
    # Touching boxes count: some parts' faces lie on the walk's grid.
    bounds[:40] = np.round(bounds[:40], 1)
    tree = PartTree(bounds, backend)
    near = NearbyPairs(tree, slack=0.05)
    qlo = np.round(rng.uniform(-3, 3, (30, 3)), 1)
    size = rng.uniform(0.0, 0.5, (30, 3))
    steps = 0
    for _ in range(60):
        qlo = qlo + rng.normal(0.0, 0.01, qlo.shape) * (rng.uniform(size=(30, 1)) < 0.8)
        for got, want in zip(near.pairs(qlo, qlo + size), tree.pairs(qlo, qlo + size)):
            assert np.array_equal(got, want)
        steps += len(want)
    assert steps > 60 and 1 < near.asked < 30  # asked again when a box left its margin
    jump = qlo + 1.0  # far from where the candidates came from: the tree is asked again
    asked = near.asked
    for got, want in zip(near.pairs(jump, jump + size), tree.pairs(jump, jump + size)):
        assert np.array_equal(got, want)
    assert near.asked == asked + 1
    fewer = near.pairs(jump[:5], jump[:5] + size[:5])  # another number of boxes: asked anew
    assert near.asked == asked + 2 and np.array_equal(
        fewer[0], tree.pairs(jump[:5], jump[:5] + size[:5])[0]
    )


def test_the_tree_rejects_bad_input() -> None:
    with pytest.raises(GeometryError, match="minimum above its maximum"):
        PartTree(np.array([[[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]]]))
    with pytest.raises(GeometryError, match="backend must be 'auto', 'rtree' or 'numpy'"):
        PartTree(np.zeros((1, 2, 3)), "kd")
    with pytest.raises(GeometryError, match=r"query boxes must be \(n, 3\)"):
        PartTree(np.zeros((1, 2, 3))).pairs(np.zeros((2, 3)), np.zeros((3, 3)))


# -- clearance -----------------------------------------------------------------------------


def test_clearance_is_the_nearest_part_among_all_of_them() -> None:
    scene = clutter(150)
    geo = SceneGeometry(scene)
    rng = np.random.default_rng(9)
    A = rng.uniform(-2, 2, (200, 3))
    B = A + rng.normal(scale=0.2, size=(200, 3))
    r = rng.uniform(0.0, 0.08, 200)
    cutoff = 0.3
    out = geo.clearance(A, B, r, cutoff)
    every = np.array([capsule_part(A, B, r, p)[0] for p in scene.parts])  # (parts, capsules)
    ref = every.min(axis=0)
    near = ref < cutoff
    assert 20 < near.sum() < 200  # some capsules are beyond the cut-off, most are not
    assert np.allclose(out.distance[near], ref[near], atol=1e-12)
    assert np.array_equal(out.part[near], every.argmin(axis=0)[near])
    assert np.all(out.distance[~near] == cutoff) and np.all(out.part[~near] == -1)
    assert np.all(out.gradient[~near] == 0)
    assert np.allclose(np.linalg.norm(out.gradient[near], axis=1), 1.0)


def test_the_table_as_one_mesh_has_the_clearance_of_its_boxes() -> None:
    A, B, r = world_capsules(posed(Hips__x=0.55, torso__flexion=60.0))
    boxes = SceneGeometry(paper_table_scene()).clearance(A, B, r)
    mesh = SceneGeometry(paper_table_scene(as_mesh=True)).clearance(A, B, r)
    assert np.any(boxes.distance < 0)  # the trunk is in the top
    assert np.max(np.abs(boxes.distance - mesh.distance)) < 2e-3


def test_the_neutral_figure_before_the_table_is_clear_and_its_thigh_is_30_cm_from_it() -> None:
    geo = SceneGeometry(paper_table_scene())
    assert geo.collision_free(NEUTRAL)
    contacts = geo.colliding_parts(NEUTRAL, margin=0.35)
    thigh = next(c for c in contacts if c.segment == "left_thigh")
    # The thigh's front at 0.4 − its capsule's surface; the top's front face is at x = 0.4.
    assert thigh.part == "table.top" and 0.25 < thigh.distance < 0.35
    assert [c.distance for c in contacts] == sorted(c.distance for c in contacts)
    assert not geo.collision_free(NEUTRAL, margin=0.35)


def test_a_figure_standing_in_the_table_collides_with_its_top_but_not_its_head() -> None:
    geo = SceneGeometry(paper_table_scene())
    pose = posed(Hips__x=1.0)  # the whole figure moved under the table, over the block
    contacts = geo.colliding_parts(pose)
    pairs = {(c.segment, c.part) for c in contacts}
    assert {("left_thigh", "table.top"), ("left_foot", "block.body")} <= pairs
    assert all(c.distance < 0 for c in contacts)
    assert not geo.collision_free(pose)
    # The chain of the head alone stands clear above the top, and so does the pelvis.
    assert geo.collision_free(pose, joints=["Head"])
    assert geo.collision_free(pose, joints=[BODY.joint("Head"), BODY.joint("Neck"), 0])
    assert not geo.collision_free(pose, joints=["LeftUpLeg"])
    # Without the table only the block is in the way; without both, nothing.
    assert {c.part for c in geo.colliding_parts(pose, ignore=("table",))} == {"block.body"}
    assert geo.collision_free(pose, ignore=("table", "block"))


def test_a_forearm_through_a_board_names_that_segment_and_part() -> None:
    pose = posed(LeftArm__abduction=40.0)  # the arm raised sideways, clear of the trunk
    elbow = pose.positions[BODY.joint("LeftForeArm")]
    wrist = pose.positions[BODY.joint("LeftHand")]
    # A 2 mm horizontal board through the middle of the forearm.
    board = box("shelf", "board", (0.1, 0.1, 0.002), tuple(0.5 * (elbow + wrist)))
    geo = SceneGeometry(Scene((SceneObject("shelf", (board,)),)))
    contacts = geo.colliding_parts(pose)
    assert {c.segment for c in contacts} == {"left_forearm"}
    assert contacts[0].part == "shelf.board"
    radius = capsules(BODY)[[c.name for c in capsules(BODY)].index("left_forearm")].radius
    assert contacts[0].distance == pytest.approx(-0.001 - radius, abs=1e-6)
    assert geo.collision_free(pose, ignore=("shelf.board",))
    assert geo.collision_free(NEUTRAL)


def test_a_grasp_contact_exempts_the_grasping_hand_only_and_needs_the_capsules_names() -> None:
    # The figure standing over the block: its left foot is in the block, its thigh in the top.
    scene = paper_table_scene()
    geo = SceneGeometry(scene)
    pose = posed(Hips__x=1.0)
    contact = grasp_contact(scene, BODY, "block", "left_hand")
    pairs = {(c.segment, c.part) for c in geo.colliding_parts(pose, contact=contact)}
    # The block is exempt for the left hand's capsules, not for the foot.
    assert ("left_foot", "block.body") in pairs and ("left_thigh", "table.top") in pairs
    assert not geo.collision_free(pose, contact=contact)
    A, B, r = world_capsules(NEUTRAL)
    with pytest.raises(GeometryError, match="contact: the capsules' names are needed"):
        geo.clearance(A, B, r, contact=contact)
    names = [c.name for c in capsules(BODY)[: len(A)]]
    out = geo.clearance(A, B, r, contact=contact, names=names)
    assert np.array_equal(out.distance, geo.clearance(A, B, r).distance)  # nothing to exempt


def test_unknown_names_are_reported_with_a_suggestion() -> None:
    geo = SceneGeometry(paper_table_scene())
    with pytest.raises(GeometryError, match=r"ignore: no object or part named 'tabel'.*'table'"):
        geo.collision_free(NEUTRAL, ignore=("tabel",))
    with pytest.raises(GeometryError, match=r"joints: the figure has no joint 'Haed'.*'Head'"):
        geo.collision_free(NEUTRAL, joints=["Haed"])
    with pytest.raises(GeometryError, match="cutoff: must be a finite distance"):
        geo.clearance(np.zeros((1, 3)), np.zeros((1, 3)), [0.0], cutoff=-1.0)


def test_an_empty_scene_is_clear_everywhere() -> None:
    geo = SceneGeometry(Scene())
    out = geo.clearance(*world_capsules(NEUTRAL), cutoff=0.2)
    assert np.all(out.distance == 0.2) and np.all(out.part == -1)
    assert geo.collision_free(NEUTRAL)


# -- the distance field for the positioners ------------------------------------------------


def test_the_point_field_has_the_shape_clearance_constraints_expect() -> None:
    geo = SceneGeometry(paper_table_scene())
    field = geo.point_distance_field(ignore=("block",))
    points = np.array([[1.0, 0.0, 0.9], [1.0, 0.0, 0.5], [1.0, 0.0, 0.73], [9.0, 0.0, 0.0]])
    d, grad = call_distance(Clearance("top", field, ("head",) * 4), points)
    assert np.allclose(d, [0.15, 0.21, -0.02, 1.0])  # the last beyond the 1 m cut-off
    assert np.allclose(grad[:2], [[0, 0, 1], [0, 0, -1]])
    assert np.all(grad[3] == 0)
    # The block is left out: right above it the nearest surface is the top's underside.
    d, _ = field(np.array([[1.0, 0.1, 0.4]]))
    assert d[0] == pytest.approx(0.31)
    with pytest.raises(GeometryError, match="no object or part named 'blok'"):
        geo.point_distance_field(ignore=("blok",))


@pytest.mark.parametrize("as_mesh", [False, True])
def test_a_head_clearance_keeps_the_head_out_of_the_top_while_the_hand_reaches_under_it(
    as_mesh: bool,
) -> None:
    geo = SceneGeometry(paper_table_scene(as_mesh))
    field = geo.point_distance_field(ignore=("block",))
    head_r = head_radius_of(BODY)
    target = (0.7, 0.1, 0.15)  # under the top, beside the block
    goal = PointGoal("left_hand", target, pivot="toes")
    base = [FeetFixed(), Balance(), JointLimits()]
    solver = ScipyIK()
    free = solver.solve(placement_problem(BODY, [goal], base)).pose()
    # Unconstrained, the figure leans its head into the top.
    assert field(free.point("head")[None])[0][0] < head_r - 0.05
    keep = Clearance("head clear of the table", field, ("head",), (head_r,))
    result = solver.solve(placement_problem(BODY, [goal], [*base, keep]))
    assert result.ok, result.message
    pose = result.pose()
    assert np.linalg.norm(pose.point("left_hand") - target) < 1e-3
    assert field(pose.point("head")[None])[0][0] >= head_r - 1e-4
    # The head's own capsule (a ball at the head point) agrees.
    A, B, r = world_capsules(pose)
    head = [c.name for c in capsules(BODY)].index("head")
    out = geo.clearance(A[[head]], B[[head]], r[[head]], ignore=("block",))
    assert out.distance[0] >= -1e-4


def test_capsules_far_from_every_part_have_no_pairs() -> None:
    geo = SceneGeometry(paper_table_scene())
    A = np.array([[10.0, 10.0, 1.0], [-10.0, 5.0, 1.0]])
    cap, part, d, grad, point = geo.pair_distances(A, A + 0.1, np.array([0.05, 0.05]), 0.5)
    assert cap.shape == part.shape == d.shape == (0,) and grad.shape == point.shape == (0, 3)
    out = geo.clearance(A, A + 0.1, np.array([0.05, 0.05]), 0.5)
    assert np.all(out.distance == 0.5) and np.all(out.part == -1)
    assert np.array_equal(out.point, A)
