"""What a grasp changes while the motion runs (paper §3.2: the grasping hand touches the
object and its support; Table 6's ``carried``: a held object goes where the hand goes;
:mod:`posplan.motion.holding`).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers.execution_scenes import (
    BLOCK_CENTRE,
    OVER_THE_BLOCK,
    REACH_GOAL,
    STAND,
    environment,
    hand_posture,
    reach_and_grasp,
)

from posplan.body import Pose, build_body
from posplan.motion.approach import CLEAR
from posplan.motion.execute import execute
from posplan.motion.holding import LIFT_ROOM, PALM_DEPTH, Holding
from posplan.motion.schedule import Motion
from posplan.motion.tracks import GRIP_SHARE, LIFT_HEIGHT, finger_params
from posplan.world.environment import Environment
from posplan.world.scene import Scene, SceneObject, box, cylinder

BODY = build_body()
#: The table's top [m] and the cube's edge [m]: the cube sits on the table, right of the figure.
TOP, EDGE = 0.75, 0.06
CUBE_AT = (0.45, -0.2, TOP + EDGE / 2)


def _scene(board: float | None = None, thick: float = EDGE) -> Scene:
    """A table with a cube ``thick`` [m] high on it, and a board whose bottom is at ``board``
    [m] over the whole table when given.
    """
    table = SceneObject("table", (box("table", "top", (0.6, 0.8, 0.04), (0.5, 0.0, TOP - 0.02)),))
    cube = SceneObject(
        "cube", (box("cube", "body", (EDGE, EDGE, thick), (0.45, -0.2, TOP + thick / 2)),)
    )
    objects = [table, cube]
    if board is not None:
        shelf = box("shelf", "board", (0.6, 0.8, 0.02), (0.5, 0.0, board + 0.01))
        objects.append(SceneObject("shelf", (shelf,), movable=False))
    return Scene(tuple(objects))


def _env(scene: Scene | None = None) -> Environment:
    return Environment.standing(_scene() if scene is None else scene, BODY)


#: Reach (0-1 s), grasp (1-1.5 s), lift (1.5-2.5 s), put down (2.5-3 s), release (3-3.5 s);
#: the left hand moves as well (it grasps nothing), and the right hand moves again later.
SCHEDULE = [
    Motion(0, "move", "reach", 0.0, 1.0, "right_hand", point=(0.45, -0.2, 0.78)),
    Motion(1, "move", "wave", 0.2, 0.8, "left_hand", point=(0.3, 0.3, 1.2)),
    Motion(2, "grasp", "grasp", 1.0, 1.5, "right_hand", obj="cube"),
    Motion(3, "lift", "lift", 1.5, 2.5, "right_hand", obj="cube"),
    Motion(4, "move", "put", 2.5, 3.0, "right_hand", point=(0.45, -0.2, 0.78)),
    Motion(5, "release", "release", 3.0, 3.5, "right_hand", obj="cube"),
    Motion(6, "move", "back", 3.6, 4.5, "right_hand", point=(0.1, -0.2, 0.9)),
]


@pytest.mark.parametrize(
    ("t", "held"),
    [(-0.1, False), (0.0, True), (0.5, True), (1.2, True), (2.9, True), (3.5, True), (3.6, False)],
)
def test_the_grasp_holds_from_the_reachs_start_to_the_releases_end(t: float, held: bool) -> None:
    expected = ("right_hand", "cube") if held else None
    assert Holding(_env()).grasp_at(SCHEDULE, t) == expected


def test_the_grasp_begins_with_the_hands_last_move_before_it() -> None:
    schedule = [
        Motion(0, "move", "approach", 0.0, 0.6, "right_hand", point=(0.3, -0.2, 0.9)),
        Motion(1, "move", "reach", 0.6, 1.0, "right_hand", point=(0.45, -0.2, 0.78)),
        Motion(2, "grasp", "grasp", 1.0, 1.5, "right_hand", obj="cube"),
    ]
    holding = Holding(_env())
    assert holding.grasp_at(schedule, 0.5) is None
    assert holding.grasp_at(schedule, 0.6) == ("right_hand", "cube")
    assert holding.grasp_at(schedule, 100.0) == ("right_hand", "cube")  # never released


def test_a_grasp_without_a_reach_holds_from_its_own_start() -> None:
    schedule = [Motion(0, "grasp", "grasp", 1.0, 1.5, "left_hand", obj="cube")]
    holding = Holding(_env())
    assert holding.grasp_at(schedule, 0.9) is None
    assert holding.grasp_at(schedule, 1.0) == ("left_hand", "cube")


def test_the_scenes_field_leaves_the_grasp_contact_out_and_none_without_parts() -> None:
    holding = Holding(_env())
    free, gripping = holding.field(SCHEDULE, -1.0), holding.field(SCHEDULE, 1.2)
    assert free is not None and gripping is not None and free is not gripping
    assert holding.field(SCHEDULE, 1.3) is gripping  # one field per grasp contact
    assert Holding(_env(Scene())).field(SCHEDULE, 1.2) is None


def test_the_fingers_close_over_the_grasp_and_open_over_the_release() -> None:
    holding = Holding(_env())
    rest = BODY.neutral()
    right, left = finger_params(BODY, "right"), finger_params(BODY, "left")
    full = rest[right] + GRIP_SHARE * (np.asarray(BODY.upper)[right] - rest[right])

    def fingers(t: float) -> np.ndarray:
        return holding.fingers(BODY, rest, SCHEDULE, t)

    np.testing.assert_allclose(fingers(0.5)[right], rest[right])
    np.testing.assert_allclose(fingers(1.25)[right], 0.5 * (rest[right] + full))
    np.testing.assert_allclose(fingers(2.0)[right], full)
    np.testing.assert_allclose(fingers(3.25)[right], 0.5 * (rest[right] + full))
    np.testing.assert_allclose(fingers(4.0)[right], rest[right])
    np.testing.assert_allclose(fingers(2.0)[left], rest[left])  # the other hand stays open


def _arm_moved(q: np.ndarray, k: int) -> np.ndarray:
    out = q.copy()
    for name, step in (
        ("RightArm.flexion", 0.08),
        ("RightForeArm.flexion", 0.05),
        ("RightHand.flexion", 0.04),
        ("torso.flexion", 0.02),
        ("Hips.x", 0.01),
    ):
        out[BODY.param_index[name]] += k * step
    return out


def test_the_held_object_follows_the_hand_rigidly_from_the_grasps_end() -> None:
    holding = Holding(_env())
    q = BODY.neutral()
    assert holding.held(Pose(BODY, q), SCHEDULE, 1.2) is None  # the fingers still closing
    assert holding.held(Pose(BODY, q), SCHEDULE, 4.0) is None  # released
    first = holding.held(Pose(BODY, q), SCHEDULE, 1.5)
    assert first is not None and (first.obj, first.hand) == ("cube", "right_hand")
    np.testing.assert_allclose(first.position, CUBE_AT, atol=1e-12)  # where the scene has it
    np.testing.assert_allclose(first.rotation, (1.0, 0.0, 0.0, 0.0), atol=1e-12)
    hand0 = Pose(BODY, q).point("right_hand")
    gap = np.linalg.norm(np.array(CUBE_AT) - hand0)
    moved_far = 0.0
    for k, t in enumerate(np.linspace(1.6, 3.4, 6), start=1):
        pose = Pose(BODY, _arm_moved(q, k))
        held = holding.held(pose, SCHEDULE, float(t))
        assert held is not None
        position = np.array(held.position)
        hand = pose.point("right_hand")
        assert np.linalg.norm(position - hand) == pytest.approx(gap, abs=1e-9)
        w, x, y, z = held.rotation
        assert w * w + x * x + y * y + z * z == pytest.approx(1.0, abs=1e-9) and w >= 0.0
        moved_far = max(moved_far, float(np.linalg.norm(position - np.array(CUBE_AT))))
    assert moved_far > 0.1  # the hand did carry it
    # Rigid: another point fixed to the hand keeps its distance as well (the wrist).
    a, b = Pose(BODY, _arm_moved(q, 2)), Pose(BODY, _arm_moved(q, 5))
    ha, hb = holding.held(a, SCHEDULE, 2.0), holding.held(b, SCHEDULE, 2.1)
    assert ha is not None and hb is not None
    da = np.linalg.norm(np.array(ha.position) - a.point("right_wrist"))
    db = np.linalg.norm(np.array(hb.position) - b.point("right_wrist"))
    assert da == pytest.approx(db, abs=1e-9)


def test_a_new_grasp_attaches_the_object_again() -> None:
    holding = Holding(_env())
    q = BODY.neutral()
    holding.held(Pose(BODY, _arm_moved(q, 3)), SCHEDULE, 2.0)
    assert holding.held(Pose(BODY, q), SCHEDULE, 1.2) is None  # back before the grasp's end
    again = holding.held(Pose(BODY, _arm_moved(q, 1)), SCHEDULE, 1.5)
    assert again is not None
    np.testing.assert_allclose(again.position, CUBE_AT, atol=1e-12)


LIFT = Motion(0, "lift", "lift", 1.5, 2.5, "right_hand", obj="cube")


def test_a_lift_in_the_open_raises_its_full_height() -> None:
    assert Holding(_env()).lift_height(LIFT) == pytest.approx(LIFT_HEIGHT)
    assert Holding(_env(Scene())).lift_height(LIFT) == LIFT_HEIGHT  # no scene
    no_object = Motion(0, "lift", "lift", 0.0, 1.0, "right_hand", obj="ghost")
    assert Holding(_env()).lift_height(no_object) == LIFT_HEIGHT


def test_a_low_board_over_the_object_lowers_the_lift() -> None:
    board = TOP + EDGE + 0.05  # 5 cm over the cube's top
    height = Holding(_env(_scene(board))).lift_height(LIFT)
    assert 0.0 < height < LIFT_HEIGHT
    assert TOP + EDGE + height <= board - LIFT_ROOM + 1e-9  # the room kept below the board
    higher = Holding(_env(_scene(board + 0.04))).lift_height(LIFT)
    assert height < higher <= LIFT_HEIGHT


def test_the_support_under_a_thin_object_is_not_over_it() -> None:
    """A 5 mm card on the table, nothing overhead: lifted its full height."""
    assert Holding(_env(_scene(thick=0.005))).lift_height(LIFT) == pytest.approx(LIFT_HEIGHT)


def test_an_object_grasped_again_is_held_from_the_second_grasps_end() -> None:
    """Picked up, let go, reached for and grasped again: between the release and the second
    grasp's end the hand carries nothing.
    """
    schedule = [
        Motion(0, "move", "reach", 0.0, 1.0, "right_hand", point=(0.45, -0.2, 0.78)),
        Motion(1, "grasp", "grasp", 1.0, 1.5, "right_hand", obj="cube"),
        Motion(2, "release", "release", 2.0, 2.5, "right_hand", obj="cube"),
        Motion(3, "move", "reach again", 3.0, 4.0, "right_hand", point=(0.45, -0.2, 0.78)),
        Motion(4, "grasp", "grasp again", 4.0, 4.5, "right_hand", obj="cube"),
    ]
    holding = Holding(_env())
    pose = Pose(BODY, BODY.neutral())
    assert holding.held(pose, schedule, 1.6) is not None
    assert holding.held(pose, schedule, 2.6) is None
    assert holding.grasp_at(schedule, 3.5) == ("right_hand", "cube")  # the contact: from the reach
    assert holding.held(pose, schedule, 3.5) is None  # reaching, not yet holding
    assert holding.held(pose, schedule, 4.2) is None  # the fingers closing
    assert holding.held(pose, schedule, 4.6) is not None


def test_only_a_hands_reach_to_a_grasp_makes_a_final_approach() -> None:
    """The reach before the grasp comes in along a normal of the cube (from above: its
    sides are too near the table for the palm), straight in from a clear pre-grasp point;
    the other hand's wave, the put down before the release and the move after it go
    straight.
    """
    holding = Holding(_env())
    pose = Pose(BODY, BODY.neutral())
    approach = holding.approach(SCHEDULE, SCHEDULE[0], pose)
    assert approach is not None
    np.testing.assert_allclose(approach.grasp, SCHEDULE[0].point)
    np.testing.assert_allclose(approach.normal, (0.0, 0.0, 1.0), atol=1e-9)
    assert approach.clearance >= CLEAR
    assert approach.pregrasp[2] > CUBE_AT[2] + EDGE  # well off the cube
    for m in SCHEDULE[1:]:
        assert holding.approach(SCHEDULE, m, pose) is None, m.action
    # A move before another move of the hand is no reach; a goal off the object neither.
    two = [
        Motion(0, "move", "approach", 0.0, 0.6, "right_hand", point=(0.3, -0.2, 0.9)),
        Motion(1, "move", "reach", 0.6, 1.0, "right_hand", point=(0.45, -0.2, 0.78)),
        Motion(2, "grasp", "grasp", 1.0, 1.5, "right_hand", obj="cube"),
    ]
    assert holding.approach(two, two[0], pose) is None
    assert holding.approach(two, two[1], pose) is not None
    away = [replace(two[1], point=(0.3, -0.2, 0.9)), two[2]]
    assert holding.approach(away, away[0], pose) is None


#: A narrow cup (2.5 cm in radius, 8 cm high: the palm's grip point in its middle leaves the
#: forearm room) on the table, ahead and to the right of the figure.
CUP_AT = (0.42, -0.22, TOP + 0.04)


def test_a_hand_reaching_a_cup_goes_no_deeper_into_it_on_the_way_than_at_the_grasp() -> None:
    """A standing reach about the pelvis to the cup's centre and its grasp, executed: every
    frame of the reach has the palm no deeper in the cup than at the grasp (within
    :data:`PALM_DEPTH`), and execution gets past the grasp.
    """
    table = SceneObject("table", (box("table", "top", (0.6, 0.8, 0.04), (0.5, 0.0, TOP - 0.02)),))
    cup = SceneObject("cup", (cylinder("cup", "body", 0.025, 0.08, CUP_AT),))
    env = _env(Scene((table, cup)))
    chart = [
        Motion(0, "move", "reach", 0.0, 1.2, "right_hand", pivot="pelvis", point=CUP_AT),
        Motion(1, "grasp", "grasp", 1.2, 1.6, "right_hand", obj="cup"),
    ]
    done = execute(env, chart, fps=30)
    assert "into the cup" not in (done.reason or ""), done.reason
    grasping = [f for f in done.frames if f.time >= 1.2 - 1e-9]
    assert grasping, f"execution stopped before the grasp: {done.reason}"
    holding = Holding(env)
    at_grasp = holding.capsule_depth(Pose(BODY, grasping[0].q), "right_hand", "cup")
    for f in done.frames:
        if f.time < 1.2 - 1e-9:
            depth = holding.capsule_depth(Pose(BODY, f.q), "right_hand", "cup")
            assert depth <= at_grasp + PALM_DEPTH, (
                f"at {f.time:.2f} s the palm is {depth * 1000:.0f} mm in the cup, "
                f"{at_grasp * 1000:.0f} mm at the grasp"
            )


def test_a_reach_deeper_on_the_way_goes_back_to_where_it_first_went_too_deep(
    tmp_path: Path,
) -> None:
    """The trouble's frame is the first one deeper than the grasp allows, not the deepest."""
    env = environment(tmp_path, "stand", STAND)
    holding = Holding(env)
    schedule = reach_and_grasp(REACH_GOAL)
    over = Pose(env.body, hand_posture(env, OVER_THE_BLOCK))
    inside = Pose(env.body, hand_posture(env, BLOCK_CENTRE))
    deeper = Pose(env.body, hand_posture(env, (0.45, -0.2, 0.935)))
    way = [env.pose, over, inside, deeper, over]
    grasp = [m for m in schedule if m.primitive == "grasp"]
    found = holding.deeper_on_the_way(grasp, schedule, over, way, 10)
    assert found is not None and found.kind == "collision" and found.part == "right_hand"
    assert found.back_to == 12  # the third frame of the way, the first inside the block
    assert holding.deeper_on_the_way(grasp, schedule, over, way, 10) is None  # judged once
