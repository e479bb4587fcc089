"""The floor as part of the scene for a swinging foot (posplan.motion.floor_field)."""

import numpy as np

from posplan.motion.floor_field import floor_distance, with_floor


def _capsule(z_a: float, z_b: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.array([[0.0, 0.0, z_a]]), np.array([[0.2, 0.0, z_b]]), np.array([0.03])


def test_floor_distance_is_the_lowest_point_height() -> None:
    A, B, r = _capsule(0.05, 0.02)
    d, grad, point = floor_distance(A, B, r)
    assert np.isclose(d[0], 0.02 - 0.03)
    assert np.allclose(grad[0], (0.0, 0.0, 1.0))
    assert np.allclose(point[0], B[0])


def test_only_the_swinging_foot_meets_the_floor() -> None:
    A = np.array([[0.0, 0.1, 0.03], [0.0, -0.1, 0.03], [0.0, 0.0, 1.0]])
    B = np.array([[0.2, 0.1, 0.03], [0.2, -0.1, 0.03], [0.0, 0.0, 1.3]])
    r = np.array([0.03, 0.03, 0.1])
    names = ["left_foot", "right_foot", "trunk"]
    field = with_floor(None, ["left"], margin=0.005)
    d, grad, _ = field(A, B, r, names)
    # The left sole stands on the floor: counted a margin nearer, so it sits on the boundary.
    assert np.isclose(d[0], 0.005)
    assert np.allclose(grad[0], (0.0, 0.0, 1.0))
    # The right foot and the trunk see no floor and, with no scene, nothing near.
    assert d[1] > 0.5 and d[2] > 0.5
    assert not grad[1].any() and not grad[2].any()


def test_the_scene_wins_where_it_is_nearer() -> None:
    A, B, r = _capsule(0.2, 0.2)

    def scene(A, B, r, names):  # a part 1 cm from the capsule, pushing it along +x
        return np.array([0.01]), np.array([[1.0, 0.0, 0.0]]), np.array(A, dtype=float)

    d, grad, _ = with_floor(scene, ["right"], margin=0.005)(A, B, r, ["right_toes"])
    assert np.isclose(d[0], 0.01) and np.allclose(grad[0], (1.0, 0.0, 0.0))
    d, grad, _ = with_floor(scene, ["right"], margin=0.005)(*_capsule(0.03, 0.2), ["right_toes"])
    assert np.isclose(d[0], 0.005) and np.allclose(grad[0], (0.0, 0.0, 1.0))
