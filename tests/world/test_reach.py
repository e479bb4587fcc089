"""The figure's reach regions (paper Table 5: horizontal and comfortable reach, the frontal
half-space) measured on figures of different builds and placements.
"""

from __future__ import annotations

from math import radians

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.world import reach

BODY = build_body()  # the ANSUR II median man, 1.756 m


def standing(body=BODY, x: float = 0.0, y: float = 0.0, facing_deg: float = 0.0) -> Pose:
    q = body.neutral().copy()
    q[body.param_index["Hips.x"]], q[body.param_index["Hips.y"]] = x, y
    q[body.param_index["Hips.yaw"]] = radians(facing_deg)
    return Pose(body, q)


def test_the_arm_is_the_shoulder_to_grip_length_of_the_figure():
    h = BODY.measures.stature
    # Joint-centre upper arm 0.162 H and forearm 0.155 H, then 0.038 H to the grip point.
    assert reach.arm_length(BODY, "right_hand") == pytest.approx((0.162 + 0.155 + 0.038) * h)
    assert reach.arm_length(BODY, "left_hand") == pytest.approx(
        reach.arm_length(BODY, "right_hand")
    )


@pytest.mark.parametrize("pivot", ["shoulder", "pelvis", "waist", "toes"])
def test_a_small_figure_reaches_less_than_a_tall_one(pivot):
    small, tall = build_body(percentile=5), build_body(percentile=95)
    r_small = reach.horizontal_reach(small, standing(small), "right_hand", pivot)[1]
    r_tall = reach.horizontal_reach(tall, standing(tall), "right_hand", pivot)[1]
    assert r_small < r_tall
    # Everything scales with stature: the radii keep the statures' ratio.
    ratio = tall.measures.stature / small.measures.stature
    assert r_tall / r_small == pytest.approx(ratio, rel=1e-9)


def test_bending_the_torso_adds_its_length_and_leaning_adds_the_functional_reach():
    pose = standing()
    centre, arm = reach.horizontal_reach(BODY, pose, "right_hand")
    assert np.allclose(centre, pose.point("right_shoulder"))
    assert arm == pytest.approx(reach.arm_length(BODY, "right_hand"))
    pelvis_centre, bent = reach.horizontal_reach(BODY, pose, "right_hand", "pelvis")
    torso = np.linalg.norm(pose.point("right_shoulder") - pose.point("pelvis"))
    assert np.allclose(pelvis_centre, pose.point("pelvis"))
    assert bent == pytest.approx(arm + torso)
    assert reach.horizontal_reach(BODY, pose, "right_hand", "waist")[1] < bent
    # Duncan's 0.42 m for men at the mean stature, 0.37 m for women.
    leaning = reach.horizontal_reach(BODY, pose, "right_hand", "toes")[1]
    assert leaning - arm == pytest.approx(0.42, abs=1e-9)
    woman = build_body(sex="female")
    lean_f = reach.horizontal_reach(woman, standing(woman), "left_hand", "toes")[1]
    assert lean_f - reach.arm_length(woman, "left_hand") == pytest.approx(0.37, abs=1e-9)


def test_the_head_reaches_by_the_upper_body_about_the_pelvis():
    pose = standing(x=1.0)
    centre, radius = reach.horizontal_reach(BODY, pose, "head")
    assert np.allclose(centre, pose.point("pelvis"))
    assert radius == pytest.approx(np.linalg.norm(pose.point("head") - pose.point("pelvis")))


def test_the_horizontal_reach_is_a_ground_distance_and_its_boundary_is_inside():
    pose = standing()
    shoulder = pose.point("right_shoulder")
    arm = reach.arm_length(BODY, "right_hand")
    on_boundary = shoulder + np.array([arm, 0.0, 0.0])
    on_boundary[2] = 0.0  # on the floor: the height does not count
    assert reach.within_horizontal_reach(BODY, pose, "right_hand", on_boundary)
    beyond = on_boundary + np.array([0.001, 0.0, 0.0])
    assert not reach.within_horizontal_reach(BODY, pose, "right_hand", beyond)
    # About the pelvis the same point 1 mm beyond the arm is within reach.
    assert reach.within_horizontal_reach(BODY, pose, "right_hand", beyond, "pelvis")


def test_bad_parts_and_pivots_are_named():
    pose = standing()
    with pytest.raises(reach.ReachError, match="'left_foot' has no reach region"):
        reach.horizontal_reach(BODY, pose, "left_foot")
    with pytest.raises(reach.ReachError, match="the right_hand does not move about the left_sh"):
        reach.horizontal_reach(BODY, pose, "right_hand", "left_shoulder")
    with pytest.raises(reach.ReachError, match="not about 'knee'"):
        reach.horizontal_reach(BODY, pose, "right_hand", "knee")
    with pytest.raises(reach.ReachError, match="the head reaches about the pelvis"):
        reach.horizontal_reach(BODY, pose, "head", "toes")


def test_the_comfortable_region_is_a_shell_in_front_of_the_body():
    pose = standing()
    region = reach.comfortable_reach(BODY, pose, "right_hand")
    arm = reach.arm_length(BODY, "right_hand")
    assert (region.inner, region.outer) == pytest.approx((0.64 * arm, 0.87 * arm))
    shoulder = pose.point("right_shoulder")
    ahead = np.array([1.0, 0.0, 0.0])
    assert region.contains(shoulder + 0.75 * arm * ahead)
    assert region.contains(shoulder + 0.64 * arm * ahead)  # elbow at 100°: the inner face
    assert not region.contains(shoulder + 0.50 * arm * ahead)  # too near: the elbow folds
    assert not region.contains(shoulder + 0.95 * arm * ahead)  # the arm nearly straight
    # At the shell's distance but behind the frontal plane through the pelvis.
    assert not region.contains(shoulder - 0.75 * arm * ahead)


def test_the_comfortable_band_at_a_height():
    region = reach.comfortable_reach(BODY, standing(), "right_hand")
    near, far = region.horizontal_band(float(region.centre[2]))
    assert (near, far) == pytest.approx((region.inner, region.outer))
    assert region.horizontal_band(0.0) is None  # the floor is beyond the standing shell


@pytest.mark.parametrize(
    ("facing", "point", "inside"),
    [
        (0.0, (0.0, 3.0, 1.0), True),  # exactly on the frontal plane
        (0.0, (0.3, 0.0, 0.0), True),
        (0.0, (-0.01, 0.0, 1.0), False),  # just behind
        (180.0, (-0.3, 0.0, 1.0), True),  # facing −x, −x is in front
        (180.0, (0.3, 0.0, 1.0), False),
    ],
)
def test_the_frontal_half_space_follows_the_facing(facing, point, inside):
    pose = standing(facing_deg=facing)
    assert reach.in_frontal_half_space(pose, np.array(point)) is inside


def test_walking_distance_is_what_the_reach_leaves_to_walk():
    pose = standing()
    assert reach.walking_distance(BODY, pose, np.array([0.3, -0.2, 1.0])) == 0.0
    ahead = reach.reach_ahead(BODY, "right_hand")
    assert reach.walking_distance(BODY, pose, np.array([3.0, 0.0, 0.5])) == pytest.approx(
        3.0 - ahead
    )
    # Behind the agent the same: it turns, then walks.
    assert reach.walking_distance(BODY, pose, np.array([-3.0, 0.0, 0.5])) == pytest.approx(
        3.0 - ahead
    )


def test_approach_positions_put_the_goal_just_inside_the_reach():
    pose = standing()
    goal = np.array([2.0, 1.0, 0.5])
    first, *others = reach.approach_positions(BODY, pose, goal, "right_hand")
    assert len(others) == 23
    walk, at, facing = first
    # The straight walk: the pelvis on the line from where it stands to the goal.
    direction = np.degrees(np.arctan2(1.0, 2.0))
    assert facing == pytest.approx(direction)
    assert at[0] * goal[1] - at[1] * goal[0] == pytest.approx(0.0, abs=1e-9)
    there = standing(x=at[0], y=at[1], facing_deg=facing)
    centre, radius = reach.horizontal_reach(BODY, there, "right_hand")
    gap = radius - reach.ground_distance(centre, goal)
    assert gap == pytest.approx(reach.REACH_MARGIN, abs=1e-9)
    assert walk == min(w for w, _, _ in [first, *others])
