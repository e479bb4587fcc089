"""Capsule-versus-part signed distances against brute force on sampled surfaces (paper §3.2)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from posplan.world.distance import (
    GeometryError,
    capsule_arrays,
    capsule_box,
    capsule_cylinder,
    capsule_mesh,
    capsule_part,
    capsule_sphere,
    point_part,
)
from posplan.world.scene import box, cylinder, mesh_part, paper_table_scene, pose_matrix, sphere

POSE = pose_matrix((0.3, -0.2, 0.8), (25.0, -40.0, 70.0))
EXTENTS = np.array([0.6, 0.3, 0.12])
RADIUS, HEIGHT = 0.15, 0.5
BALL = 0.2


def grid(n: int) -> np.ndarray:
    """n × n points of [−1, 1]², flattened (n², 2)."""
    u = np.linspace(-1.0, 1.0, n)
    return np.stack(np.meshgrid(u, u), axis=-1).reshape(-1, 2)


def box_surface(n: int = 150) -> np.ndarray:
    """Points on the box's six faces, in its own frame."""
    half, uv, out = EXTENTS / 2, grid(n), []
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        for sign in (-1.0, 1.0):
            p = np.zeros((len(uv), 3))
            p[:, others] = uv * half[others]
            p[:, axis] = sign * half[axis]
            out.append(p)
    return np.concatenate(out)


def cylinder_surface(n: int = 300) -> np.ndarray:
    """Points on the side and both caps, in its own frame."""
    ang = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    z = np.linspace(-HEIGHT / 2, HEIGHT / 2, n // 2)
    a, zz = np.meshgrid(ang, z)
    side = np.stack([RADIUS * np.cos(a), RADIUS * np.sin(a), zz], -1).reshape(-1, 3)
    rho, a2 = np.meshgrid(np.linspace(0.0, RADIUS, n // 4), ang)
    disc = np.stack([rho * np.cos(a2), rho * np.sin(a2)], -1).reshape(-1, 2)
    caps = [np.column_stack([disc, np.full(len(disc), s * HEIGHT / 2)]) for s in (-1, 1)]
    return np.concatenate([side, *caps])


def sphere_surface(n: int = 30000) -> np.ndarray:
    k = np.arange(n) + 0.5
    phi, theta = np.arccos(1 - 2 * k / n), np.pi * (1 + 5**0.5) * k
    return BALL * np.column_stack(
        [np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]
    )


def inside(kind: str, x: np.ndarray) -> np.ndarray:
    if kind == "box":
        return np.all(np.abs(x) <= EXTENTS / 2, axis=-1)
    if kind == "cylinder":
        return (np.hypot(x[..., 0], x[..., 1]) <= RADIUS) & (np.abs(x[..., 2]) <= HEIGHT / 2)
    return np.linalg.norm(x, axis=-1) <= BALL


SURFACES = {"box": box_surface, "cylinder": cylinder_surface, "sphere": sphere_surface}


def exact(kind: str, A, B, r):
    if kind == "box":
        return capsule_box(A, B, r, POSE, EXTENTS)
    if kind == "cylinder":
        return capsule_cylinder(A, B, r, POSE, RADIUS, HEIGHT)
    return capsule_sphere(A, B, r, POSE[:3, 3], BALL)


def brute(kind: str, A, B, r, steps: int = 401) -> np.ndarray:
    """min over axis samples of ±(distance to the nearest surface sample) − r, the sign from
    a containment test in the part's frame: no code of the module under test.
    """
    surface = cKDTree(SURFACES[kind]())
    rot, origin = POSE[:3, :3], POSE[:3, 3]
    a, b = (A - origin) @ rot, (B - origin) @ rot
    t = np.linspace(0.0, 1.0, steps)
    axis = a[:, None] + t[None, :, None] * (b - a)[:, None]
    near = surface.query(axis.reshape(-1, 3))[0].reshape(axis.shape[:2])
    return np.min(np.where(inside(kind, axis), -near, near), axis=1) - r


def random_capsules(seed: int, n: int, spread: float):
    rng = np.random.default_rng(seed)
    A = POSE[:3, 3] + rng.normal(scale=spread, size=(n, 3))
    B = A + rng.normal(scale=0.25, size=(n, 3))
    return A, B, rng.uniform(0.0, 0.05, n)


# Sampling resolution: the surface grids' gaps (a few mm) and the axis steps (about 1 mm)
# bound brute's error [m].
TOLERANCE = {"box": 0.0015, "cylinder": 0.0015, "sphere": 0.0015}


@pytest.mark.parametrize("kind", ["box", "cylinder", "sphere"])
def test_signed_distance_matches_brute_force_over_sampled_surfaces(kind: str) -> None:
    A, B, r = random_capsules(seed=7, n=60, spread=0.35)
    d, grad, p = exact(kind, A, B, r)
    ref = brute(kind, A, B, r)
    assert np.max(np.abs(d - ref)) < TOLERANCE[kind]
    # Both signs occur, and they agree wherever the answer is not within sampling of zero.
    clear = np.abs(ref) > TOLERANCE[kind]
    assert np.any(ref[clear] < 0) and np.any(ref[clear] > 0)
    assert np.array_equal(d[clear] < 0, ref[clear] < 0)
    # The reported point lies on the segment and the gradient is a unit vector.
    t = np.einsum("ni,ni->n", p - A, B - A) / np.einsum("ni,ni->n", B - A, B - A)
    assert np.allclose(A + t[:, None] * (B - A), p, atol=1e-9)
    assert np.all((t > -1e-9) & (t < 1 + 1e-9))
    assert np.allclose(np.linalg.norm(grad, axis=1), 1.0)


@pytest.mark.parametrize("kind", ["box", "cylinder", "sphere"])
def test_the_gradient_matches_finite_differences_of_a_translation(kind: str) -> None:
    A, B, r = random_capsules(seed=11, n=80, spread=0.5)
    d, grad, _ = exact(kind, A, B, r)
    h = 1e-6
    fd = np.zeros_like(grad)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd[:, k] = (exact(kind, A + e, B + e, r)[0] - exact(kind, A - e, B - e, r)[0]) / (2 * h)
    # Away from the part the field is smooth: translating the capsule moves its axis point.
    smooth = d + r > 0.01
    assert smooth.sum() > 40
    assert np.max(np.abs(fd[smooth] - grad[smooth])) < 1e-5


def test_a_capsule_touching_a_face_has_distance_zero_and_the_face_normal() -> None:
    r = 0.05
    top = EXTENTS[2] / 2 + r
    local = np.array([[-0.2, 0.05, top], [0.25, -0.1, top]])
    A, B = (POSE[:3, :3] @ local.T).T + POSE[:3, 3]
    d, grad, _ = capsule_box(A[None], B[None], [r], POSE, EXTENTS)
    assert d[0] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(grad[0], POSE[:3, 2])


def test_a_capsule_inside_a_box_gets_minus_its_depth_through_the_nearest_face() -> None:
    # Box 1 × 0.6 × 0.4 at the origin: from the centre line the nearest faces are z = ±0.2.
    d, grad, _ = capsule_box(
        [[-0.1, 0.0, 0.0]], [[0.1, 0.0, 0.0]], [0.03], np.eye(4), (1, 0.6, 0.4)
    )
    assert d[0] == pytest.approx(-0.23)
    assert abs(grad[0, 2]) == pytest.approx(1.0)
    # Off centre the deepest point of the axis is the one farthest from every face.
    d, _, p = capsule_box([[0.0, 0.0, 0.15]], [[0.0, 0.0, -0.1]], [0.0], np.eye(4), (1, 0.6, 0.4))
    assert d[0] == pytest.approx(-0.2)
    assert p[0, 2] == pytest.approx(0.0, abs=1e-9)


def test_a_capsule_through_a_box_is_penetrating() -> None:
    d, _, p = capsule_box([[-2.0, 0.1, 0.0]], [[2.0, 0.1, 0.0]], [0.01], np.eye(4), (1, 1, 1))
    assert d[0] == pytest.approx(-0.41)
    assert abs(p[0, 0]) <= 0.1 + 1e-9  # where no face is nearer than y's


def test_capsules_parallel_to_a_cylinder_axis() -> None:
    pose = pose_matrix((1.0, 2.0, 0.5))
    # Beside it: the radial gap, the gradient radial.
    d, grad, _ = capsule_cylinder([[1.5, 2.0, 0.1]], [[1.5, 2.0, 0.9]], [0.05], pose, 0.2, 1.0)
    assert d[0] == pytest.approx(0.25)
    assert np.allclose(grad[0], [1.0, 0.0, 0.0])
    # On the axis, inside: the depth is the radius (the caps are farther).
    d, grad, _ = capsule_cylinder([[1.0, 2.0, 0.4]], [[1.0, 2.0, 0.6]], [0.01], pose, 0.2, 1.0)
    assert d[0] == pytest.approx(-0.21)
    assert grad[0, 2] == pytest.approx(0.0)
    # Above it, along the axis: the gap to the cap.
    d, grad, _ = capsule_cylinder([[1.0, 2.0, 1.3]], [[1.0, 2.0, 2.0]], [0.1], pose, 0.2, 1.0)
    assert d[0] == pytest.approx(0.2)
    assert np.allclose(grad[0], [0.0, 0.0, 1.0])


def test_a_capsule_past_a_cylinders_rim_is_measured_to_the_rim() -> None:
    # A horizontal segment above the top cap and beyond the side: nearest to the rim circle.
    d, _, p = capsule_cylinder([[0.5, -1.0, 0.8]], [[0.5, 1.0, 0.8]], [0.0], np.eye(4), 0.3, 1.0)
    assert d[0] == pytest.approx(np.hypot(0.2, 0.3), abs=1e-12)
    assert p[0, 1] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("kind", ["box", "cylinder", "sphere"])
def test_a_degenerate_capsule_is_a_sphere(kind: str) -> None:
    rng = np.random.default_rng(3)
    centres = POSE[:3, 3] + rng.normal(scale=0.4, size=(30, 3))
    r = rng.uniform(0.0, 0.1, 30)
    d, grad, p = exact(kind, centres, centres, r)
    ref = brute(kind, centres, centres, r, steps=1)
    assert np.max(np.abs(d - ref)) < TOLERANCE[kind]
    assert np.array_equal(p, centres)


def test_a_ball_against_a_sphere_is_the_gap_between_centres() -> None:
    d, grad, _ = capsule_sphere([[0.0, 0.0, 1.0]], [[0.0, 0.0, 1.0]], [0.1], (0, 0, 0), 0.5)
    assert d[0] == pytest.approx(0.4)
    assert np.allclose(grad[0], [0.0, 0.0, 1.0])


def test_a_point_at_a_box_corner_is_its_euclidean_distance() -> None:
    d, grad = point_part([[1.0, 1.0, 0.0]], box("o", "p", (1, 1, 1), (0, 0, 0)))
    assert d[0] == pytest.approx(np.sqrt(0.5))
    assert np.allclose(grad[0], [np.sqrt(0.5), np.sqrt(0.5), 0.0])


# -- meshes --------------------------------------------------------------------------------


def box_mesh() -> trimesh.Trimesh:
    mesh = trimesh.creation.box(extents=EXTENTS)
    mesh.apply_transform(POSE)
    return mesh


def test_a_box_as_a_mesh_gives_the_exact_boxs_distances() -> None:
    A, B, r = random_capsules(seed=5, n=80, spread=0.35)
    d, grad, _ = capsule_mesh(A, B, r, box_mesh())
    ref, ref_grad, _ = capsule_box(A, B, r, POSE, EXTENTS)
    # Never below the true distance (every value is an axis point's), and close above it.
    assert np.all(d >= ref - 1e-9)
    assert np.max(d - ref) < 1e-3
    assert np.array_equal(d < 0, ref < 0)
    outside = ref + r > 1e-3
    assert np.min(np.einsum("ni,ni->n", grad[outside], ref_grad[outside])) > 0.99


def test_a_capsule_parallel_to_a_mesh_face_is_exact() -> None:
    r = 0.02
    local = np.array([[-0.25, 0.0, 0.2], [0.25, 0.05, 0.2]])  # 0.14 above the top face
    A, B = (POSE[:3, :3] @ local.T).T + POSE[:3, 3]
    d, grad, _ = capsule_mesh(A[None], B[None], [r], box_mesh())
    assert d[0] == pytest.approx(0.2 - EXTENTS[2] / 2 - r, abs=1e-9)
    assert np.allclose(grad[0], POSE[:3, 2])


def test_the_fused_table_mesh_matches_its_boxes() -> None:
    boxes = paper_table_scene().parts[:5]
    fused = paper_table_scene(as_mesh=True).parts[0]
    rng = np.random.default_rng(2)
    A = rng.uniform((0.3, -0.5, 0.0), (1.7, 0.5, 1.0), size=(40, 3))
    B = A + rng.normal(scale=0.2, size=(40, 3))
    r = np.full(40, 0.03)
    ref = np.min([capsule_part(A, B, r, p)[0] for p in boxes], axis=0)
    d, _, _ = capsule_part(A, B, r, fused)
    clear = ref > 0
    assert np.max(np.abs(d[clear] - ref[clear])) < 2e-3
    # Inside the fused mesh the sign is right (the depth, of the union, may differ).
    assert np.array_equal(d < -1e-3, ref < -1e-3)


def test_an_open_mesh_has_no_inside() -> None:
    sheet = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    part = mesh_part("o", "sheet", sheet)
    d, grad = point_part([[0.2, 0.2, 0.3], [0.2, 0.2, -0.3]], part)
    assert np.allclose(d, [0.3, 0.3])
    assert np.allclose(grad, [[0, 0, 1], [0, 0, -1]])


def test_capsule_part_dispatches_every_kind() -> None:
    A, B, r = np.array([[0.0, 0.0, 2.0]]), np.array([[0.0, 0.0, 3.0]]), np.array([0.1])
    parts = [
        box("o", "b", (1, 1, 1), (0, 0, 0)),
        cylinder("o", "c", 0.5, 1.0, (0, 0, 0)),
        sphere("o", "s", 0.5, (0, 0, 0)),
    ]
    parts.append(mesh_part("o", "m", trimesh.creation.box(extents=(1, 1, 1))))
    for part in parts:
        assert capsule_part(A, B, r, part)[0][0] == pytest.approx(1.4, abs=1e-9)


# -- bad input -----------------------------------------------------------------------------


def test_mismatched_end_points_are_named() -> None:
    with pytest.raises(GeometryError, match=r"end points A and B must both be \(n, 3\)"):
        capsule_box(np.zeros((2, 3)), np.zeros((3, 3)), [0.1, 0.1], np.eye(4), (1, 1, 1))


def test_a_wrong_number_of_radii_is_named() -> None:
    with pytest.raises(GeometryError, match=r"the radii r must be \(2,\), got \(3,\)"):
        capsule_sphere(np.zeros((2, 3)), np.ones((2, 3)), [0.1] * 3, (0, 0, 0), 1.0)


def test_a_negative_radius_is_named() -> None:
    with pytest.raises(GeometryError, match="a radius r is negative"):
        capsule_cylinder(np.zeros((1, 3)), np.ones((1, 3)), [-0.1], np.eye(4), 0.2, 1.0)


def test_non_finite_end_points_are_named() -> None:
    with pytest.raises(GeometryError, match="B holds non-finite numbers"):
        capsule_box(np.zeros((1, 3)), [[0.0, np.nan, 0.0]], [0.1], np.eye(4), (1, 1, 1))


def test_arrays_already_checked_pass_as_they_are_and_bad_ones_are_still_named() -> None:
    A, B, r = np.zeros((2, 3)), np.ones((2, 3)), np.array([0.1, 0.2])
    out = capsule_arrays(A, B, r)
    assert out[0] is A and out[1] is B and out[2] is r
    # Huge but finite numbers overflow the quick sum and go through the full check.
    huge = np.full((2, 3), 1e308)
    assert np.array_equal(capsule_arrays(huge, huge, r)[0], huge)
    with pytest.raises(GeometryError, match="A holds non-finite numbers"):
        capsule_arrays(np.array([[0.0, np.inf, 0.0], [0.0, 0.0, 0.0]]), B, r)
    with pytest.raises(GeometryError, match="r holds non-finite numbers"):
        capsule_arrays(A, B, np.array([0.1, np.nan]))
    with pytest.raises(GeometryError, match="a radius r is negative"):
        capsule_arrays(A, B, np.array([0.1, -0.2]))
    with pytest.raises(GeometryError, match=r"the radii r must be \(2,\)"):
        capsule_arrays(A, B, np.array([0.1, 0.2, 0.3]))
    with pytest.raises(GeometryError, match=r"end points A and B must both be \(n, 3\)"):
        capsule_arrays(A, np.ones((3, 3)), r)
