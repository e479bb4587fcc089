"""A reach's final approach to its grasp (paper §3.2: the hand gets to the goal position
collision-free, touching its object, not passing through it; :mod:`posplan.motion.approach`),
on small built scenes: a cup on a table, a flat phone, a cube under a board, and the reach's
track bent through the pre-grasp point.
"""

from __future__ import annotations

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.motion.approach import (
    APPROACH_SHARE,
    CLEAR,
    STANDOFF_RANGE,
    Approach,
    approach_normals,
    plan_approach,
)
from posplan.motion.schedule import Motion
from posplan.motion.tracks import start_track
from posplan.world.collision import SceneGeometry
from posplan.world.scene import Scene, SceneObject, box, cylinder

BODY = build_body()
NEUTRAL = Pose(BODY, BODY.neutral())
#: The palm capsule's radius [m] (2.9 cm at 1.75 m).
RADIUS = 0.029
#: The table's top [m]; the cup (4 cm in radius, 10 cm high) stands on it, ahead.
TOP = 0.75
CUP = np.array([0.5, -0.2, TOP + 0.05])


def _scene(*extra: SceneObject, thing: SceneObject | None = None) -> Scene:
    table = SceneObject("table", (box("table", "top", (0.6, 0.8, 0.04), (0.5, 0.0, TOP - 0.02)),))
    cup = SceneObject("cup", (cylinder("cup", "body", 0.04, 0.1, tuple(CUP)),))
    return Scene((table, thing or cup, *extra))


def _room(scene: Scene, points: np.ndarray, ignore: str) -> np.ndarray:
    """The distance [m] of each point to the scene's parts but ``ignore``'s, and the floor."""
    d, _ = SceneGeometry(scene).point_distance_field(ignore=[ignore])(points)
    return np.minimum(d, points[:, 2])


def _way_in(a: Approach, surface: float) -> np.ndarray:
    n = np.asarray(a.normal)
    return np.asarray(a.grasp) + np.linspace(surface, a.standoff, 9)[:, None] * n


def test_a_cup_is_approached_from_the_side_the_hand_comes_from() -> None:
    scene = _scene()
    hand = np.array([0.1, -0.2, 0.9])  # toward -x, a little above
    a = plan_approach(SceneGeometry(scene), scene.object("cup"), CUP, hand, RADIUS)
    n = np.asarray(a.normal)
    # The cylinder's side facing the hand: horizontal, toward it.
    np.testing.assert_allclose(n, (-1.0, 0.0, 0.0), atol=1e-9)
    # Beyond the cup's side (4 cm) by its largest extent (10 cm), within the range.
    assert a.standoff == pytest.approx(0.04 + STANDOFF_RANGE[1], abs=2e-3)
    room = _room(scene, _way_in(a, 0.04), "cup")
    assert np.all(room - RADIUS >= CLEAR), room
    assert a.clearance >= CLEAR
    assert a.share == APPROACH_SHARE


def test_a_flat_object_is_approached_from_above() -> None:
    """A phone 1 cm thick: every way in from the side scrapes the table, so straight down."""
    phone = SceneObject("phone", (box("phone", "body", (0.15, 0.075, 0.01), (0.5, -0.2, 0.755)),))
    scene = _scene(thing=phone)
    grasp = np.array([0.5, -0.2, 0.755])
    a = plan_approach(SceneGeometry(scene), phone, grasp, np.array([0.1, -0.2, 0.9]), RADIUS)
    np.testing.assert_allclose(a.normal, (0.0, 0.0, 1.0), atol=1e-9)
    assert a.clearance >= CLEAR
    # Its top 5 mm over the grasp point; its largest extent (15 cm) beyond the range's top.
    assert a.standoff == pytest.approx(0.005 + STANDOFF_RANGE[1], abs=1e-3)


def test_under_a_board_and_before_a_wall_the_clearest_side_is_taken() -> None:
    """The hand comes from above, but a board lies 3 cm over the cup and a wall stands just
    beyond it: neither straight up nor the far side is clear, a side face is.
    """
    board = SceneObject("shelf", (box("shelf", "board", (0.6, 0.8, 0.02), (0.5, 0.0, 0.89)),))
    wall = SceneObject("wall", (box("wall", "body", (0.05, 1.0, 1.0), (0.57, 0.0, 0.5)),))
    scene = _scene(board, wall)
    hand = CUP + np.array([0.02, 0.0, 0.5])  # above, a little beyond: toward the wall
    a = plan_approach(SceneGeometry(scene), scene.object("cup"), CUP, hand, RADIUS)
    n = np.asarray(a.normal)
    assert abs(n[2]) < 1e-9, n  # not up: the board is there
    assert n[0] < 0.5, n  # not toward the wall
    assert a.clearance >= CLEAR
    room = _room(scene, _way_in(a, 0.04), "cup")
    assert np.all(room - RADIUS >= CLEAR), room


def test_no_candidate_comes_from_below() -> None:
    scene = _scene()
    low = np.array([0.3, -0.2, 0.2])  # under the table
    normals = approach_normals(scene.object("cup"), CUP, low)
    assert normals, "no candidate"
    assert all(n[2] >= -1e-9 for n in normals)
    np.testing.assert_allclose(normals[0], (-1.0, 0.0, 0.0), atol=1e-9)  # projected level


def test_the_reach_goes_to_the_stand_off_and_then_straight_in_along_the_normal() -> None:
    """The track's last :data:`APPROACH_SHARE` of the interval lies on the normal's line,
    going monotonically in from the pre-grasp point to the goal; before that it goes to the
    pre-grasp point from where the hand was.
    """
    goal = (0.45, -0.25, 1.1)
    a = Approach(goal, (-1.0, 0.0, 0.0), 0.1)
    m = Motion(0, "move", "reach", 1.0, 3.0, "right_hand", pivot="right_shoulder", point=goal)
    track = start_track(m, NEUTRAL, approach=a)
    split = a.split(m.start, m.end)
    assert split == pytest.approx(3.0 - APPROACH_SHARE * 2.0)
    np.testing.assert_allclose(track.target(1.0, NEUTRAL), NEUTRAL.point("right_hand"))
    np.testing.assert_allclose(track.target(split, NEUTRAL), a.pregrasp, atol=1e-12)
    np.testing.assert_allclose(track.target(3.0, NEUTRAL), goal, atol=1e-12)
    n, g = np.asarray(a.normal), np.asarray(goal)
    along = []
    for t in np.linspace(split, 3.0, 12):
        p = track.target(float(t), NEUTRAL)
        off = (p - g) - ((p - g) @ n) * n
        assert np.linalg.norm(off) < 1e-12, (t, off)
        along.append(float((p - g) @ n))
    assert np.all(np.diff(along) <= 1e-12) and along[0] == pytest.approx(0.1)
    # At rest at the pre-grasp point: no jump in speed where the legs meet.
    dt = 1e-4
    before = track.target(split - dt, NEUTRAL) - track.target(split - 2 * dt, NEUTRAL)
    after = track.target(split + 2 * dt, NEUTRAL) - track.target(split + dt, NEUTRAL)
    assert np.linalg.norm(before) / dt < 1e-3 and np.linalg.norm(after) / dt < 1e-3
