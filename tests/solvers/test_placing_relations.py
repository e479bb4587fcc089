"""Where a part must be for a condition to hold (paper Table 5, §3.2, §2.2 rules 4–6), asked
of the standing agent before the paper's table through ``position-of``: the lowered pelvis,
the eyes that see under the table, the feet under a pelvis; and the relation's registration.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers.relations import BODY, holds, part, pos, values, world

from posplan.compiler.terms import Struct, Var
from posplan.plugins import plugins
from posplan.solvers.placing_relations import (
    POSITION_OF,
    position_of,
    register_placing_relations,
)
from posplan.world import placing, reach
from posplan.world.arguments import RelationError
from posplan.world.discovery import discover
from posplan.world.scene import paper_table_scene

TOP_HEIGHT = 0.75  # the paper table's top face [m]


def comfortable(goal, hand, pivot):
    return Struct("within-comfortable-reach", (goal, part(hand), part(pivot)))


# --- the lowered pelvis (squat, squat and bend) -------------------------------------------


def test_a_lowered_pelvis_bends_the_hand_to_the_block_under_the_table(rel):
    w = world(at=(0.3, 0.1))
    standing = w.environment.pose.point("pelvis")
    answers = position_of(w, Var(0), part("pelvis"), comfortable("block", "right_hand", "pelvis"))
    heights = [values(a[0])[2] for a in answers]
    assert heights and all(h < standing[2] - 0.3 for h in heights)  # well below standing
    assert heights == sorted(heights, reverse=True)  # lowered as little as needed first
    assert all(values(a[0])[:2] == pytest.approx([0.3, 0.1]) for a in answers)
    # The block is more than an arm's length away: the upright squat alone does not reach.
    assert (
        position_of(w, Var(0), part("pelvis"), comfortable("block", "right_hand", "right_shoulder"))
        == []
    )


def test_squatting_brings_a_low_point_into_the_comfortable_shell_of_the_shoulder(rel):
    w = world()
    goal = np.array([0.42, 0.0, 0.75])  # straight ahead, at the height of a table top
    answers = position_of(
        w, Var(0), part("pelvis"), comfortable(pos(*goal), "right_hand", "right_shoulder")
    )
    assert answers
    pelvis = w.environment.pose.point("pelvis")
    shoulder = w.environment.pose.point("right_shoulder")
    arm = reach.arm_length(BODY, "right_hand")
    lo, hi = (f * arm for f in reach.COMFORT_FRACTIONS)
    s = shoulder - pelvis
    for a in answers:
        at = np.array(values(a[0]))
        drop = pelvis[2] - at[2]
        assert drop > 0.0
        # Upright, or (lowered deeper) leaning forward with the thighs by one of the tilts.
        tilts = placing.SQUAT_TILTS_DEG if drop > placing.SQUAT_DEPTH else (0,)
        distances = []
        for t in np.radians(tilts):
            ahead, up = s[0] * np.cos(t) + s[2] * np.sin(t), s[2] * np.cos(t) - s[0] * np.sin(t)
            distances.append(np.linalg.norm(goal - (at + [ahead, s[1], up])))
        assert any(lo - 1e-9 <= d <= hi + 1e-9 for d in distances)
    # A bound position is checked: the first answer holds, the standing pelvis does not.
    assert position_of(
        w, answers[0][0], part("pelvis"), comfortable(pos(*goal), "right_hand", "right_shoulder")
    )
    assert (
        position_of(
            w, pos(*pelvis), part("pelvis"), comfortable(pos(*goal), "right_hand", "right_shoulder")
        )
        == []
    )


def test_a_pivot_the_hand_does_not_move_about_is_named(rel):
    with pytest.raises(RelationError, match=r"`within-comfortable-reach`: argument 3 \(Pivot\)"):
        position_of(world(), Var(0), part("pelvis"), comfortable("block", "right_hand", "head"))


# --- the eyes ------------------------------------------------------------------------------


@pytest.mark.parametrize("as_mesh", [False, True])
def test_eyes_that_see_the_block_under_the_table_are_below_its_top(rel, as_mesh):
    w = world(paper_table_scene(as_mesh), at=(0.3, 0.1))  # at the table's edge
    env = w.environment
    block = env.scene.object("block").centre
    assert not env.sight.visible(env.pose.point("eyes"), block, ("block",))  # occluded now
    answers = position_of(
        w, Var(0), part("eyes"), Struct("within-view-of", ("block", part("eyes")))
    )
    assert answers
    eyes = [np.array(values(a[0])) for a in answers]
    here = env.pose.point("eyes")
    fixed = [e for e in eyes if np.hypot(*(e[:2] - here[:2])) <= 0.3 + 1e-9]
    assert fixed and eyes[: len(fixed)] == fixed  # the feet fixed first
    # With the feet at the table's edge only eyes under the top see the block; stepping back,
    # or to the table's free sides beyond its edges, higher eyes see it too.
    assert all(e[2] < TOP_HEIGHT for e in fixed)
    assert any(e[2] > TOP_HEIGHT and abs(e[1] - 0.1) > 0.4 for e in eyes)  # from a side
    moves = [np.linalg.norm(e - here) for e in fixed]
    assert moves == sorted(moves)  # the least eye motion first
    # Asked for the block's centre (as goal-position-of gives it), the block hides nothing.
    centre = Struct("within-view-of", (pos(*block), part("eyes")))
    assert [values(a[0]) for a in position_of(w, Var(0), part("eyes"), centre)] == [
        values(a[0]) for a in answers
    ]


def test_the_eyes_are_placed_once_for_each_way_of_seeing(rel):
    # Near-duplicates (5 cm lower, bent 15 cm further) would only multiply the plans tried
    # when a later goal fails whatever the eyes do: the feet fixed, and each free side of
    # the block, give one place each.
    w = world(paper_table_scene(), at=(0.3, 0.1))
    env = w.environment
    block = env.scene.object("block").centre
    answers = position_of(
        w, Var(0), part("eyes"), Struct("within-view-of", ("block", part("eyes")))
    )
    eyes = [np.array(values(a[0])) for a in answers]
    sides = discover(env.scene, block, ignore=("block.body",)).sectors
    assert 2 <= len(eyes) <= 1 + len(sides)
    assert all(env.sight.visible(e, block, ("block.body",)) for e in eyes)
    # The first is where the eyes move least, the feet fixed: just low enough to see.
    here = env.pose.point("eyes")
    assert np.hypot(*(eyes[0][:2] - here[:2])) <= placing.EYE_SHIFT + 1e-9
    above = eyes[0] + np.array([0.0, 0.0, placing.EYE_STEP])
    assert not env.sight.visible(above, block, ("block.body",))


def test_a_point_inside_an_object_is_not_hidden_by_it(rel):
    w = world(at=(1.0, -1.2), facing=90.0)  # beside the table, facing the block
    centre = pos(*w.environment.scene.object("block").centre)
    assert holds(rel.within_view_of(w, centre, part("eyes")))  # seen under the top's edge
    assert holds(rel.within_view_of(w, "block", part("eyes")))
    away = world(at=(1.0, -1.2), facing=-90.0)
    assert not holds(rel.within_view_of(away, centre, part("eyes")))  # behind the agent


# --- the feet -----------------------------------------------------------------------------


def test_the_feet_under_a_pelvis_stand_on_the_ground_a_stance_apart(rel):
    w = world()
    where = Struct("supporting", (part("pelvis"), pos(0.5, 0.2, 0.93)))
    feet = ("left_foot", "right_foot")
    (left,), (right,) = (position_of(w, Var(0), part(f), where) for f in feet)
    left, right = np.array(values(left[0])), np.array(values(right[0]))
    assert left[2] == pytest.approx(0.0, abs=0.01) and right[2] == pytest.approx(0.0, abs=0.01)
    assert np.linalg.norm(left - right) == pytest.approx(0.17, abs=0.01)
    assert (left + right)[:2] / 2 == pytest.approx([0.5, 0.2])
    assert left[1] > right[1]  # facing +x, the left foot is on the +y side


def test_the_feet_facing_a_direction_turn_about_the_pelvis(rel):
    w = world()
    facing = Struct("facing", ("ag", pos(0.0, 1.0, 0.0)))
    left = values(position_of(w, Var(0), part("left_foot"), facing)[0][0])
    assert left[0] < -0.08 and left[1] == pytest.approx(0.0, abs=1e-9)  # facing +y: left is -x
    assert position_of(w, Var(0), part("left_foot"), Struct("facing", ("ag", pos(0, 0, 1)))) == []


def test_a_condition_posplan_does_not_know_is_named(rel):
    with pytest.raises(RelationError, match=r"argument 3 \(Condition\) must be a condition"):
        position_of(world(), Var(0), part("left_foot"), Struct("levitating", ("ag",)))
    with pytest.raises(RelationError, match=r"argument 2 \(Part\) must be a bound part"):
        position_of(world(), Var(0), Var(1), Struct("facing", ("ag", pos(0, 1, 0))))


# --- registration -------------------------------------------------------------------------


def test_registering_after_a_reset_brings_back_position_of_and_the_worlds_relations(rel):
    first = register_placing_relations()
    assert register_placing_relations() == first  # twice is harmless
    plugins.reset()
    assert plugins.get("position-of/3") is None and plugins.get("under/2") is None
    specs = register_placing_relations()
    assert POSITION_OF in specs and plugins.get("position-of/3") is POSITION_OF
    assert plugins.get("under/2") is next(s for s in rel.SPECS if s.key == "under/2")
    assert {"position-of/3", "within-view-of/2"} <= set(world().relations)


def test_position_of_has_the_signature_the_prelude_declares(rel):
    from posplan.compiler.compile import compile_text

    plugins.reset()  # the prelude's own declaration
    declared = compile_text("task t(Ag): ?under(block, table).", "t.rules", use_cache=False)
    sig = declared.signatures["position-of/3"]
    assert sig.kind == POSITION_OF.kind
    assert [p.mode for p in sig.params] == ["out", "any", "any"]
    assert [p.name for p in sig.params] == ["Position", "Part", "Condition"]
    register_placing_relations()
