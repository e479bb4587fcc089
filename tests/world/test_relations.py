"""The spatial relations of paper Table 5 and §3.2 as the planner's world answers them, on
hand-built scenes: registration, seeing, reaching, where to stand, walking, the functions of
Rule 1, and the planner asking them (under, on top, in front, left and right are in
``test_relations_places.py``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.relations import BODY, holds, panel_scene, part, pos, values, world

from posplan.body import build_body
from posplan.compiler import check_rules
from posplan.compiler.compile import compile_text
from posplan.compiler.terms import PART, Struct, Var, list_items
from posplan.planner.plan import Planner
from posplan.planner.simulated_world import SimulatedWorld
from posplan.planner.state import PlanFailed
from posplan.plugins import plugins
from posplan.solvers.placing_relations import POSITION_OF, register_placing_relations
from posplan.world import reach
from posplan.world.arguments import NoValue, RelationError
from posplan.world.environment import Environment, NoSceneError
from posplan.world.scene import Scene, SceneObject, box, paper_table_scene
from posplan.world.taskfile import load_task

# --- registration -------------------------------------------------------------------------


def test_the_plugins_have_the_prelude_signatures(rel):
    # turn-angle is declared by the standard stepping rules, the others by the prelude.
    text = "import stepping.\ntask t(Ag): ?under(block, table)."
    plugins.reset()  # the prelude's own declarations
    declared = compile_text(text, "t.rules", use_cache=False).signatures
    register_placing_relations()
    result = check_rules(texts=[("t.rules", text)])
    assert result.errors == ()  # no plug-in conflicts with its declaration
    for spec in rel.SPECS:
        sig = declared[spec.key]
        assert sig.kind == spec.kind
        assert result.program.signatures[spec.key].params == sig.params
    assert [p.mode for p in declared["position-of/3"].params] == ["out", "any", "any"]
    bare = compile_text("no prelude.\nok(P) :- ?goal-position-of(block, P).", use_cache=False)
    assert [p.mode for p in bare.signatures["goal-position-of/2"].params] == ["any", "out"]


def test_registering_twice_is_harmless_and_registering_after_a_reset_restores_them(rel):
    first = rel.register_world_relations()
    assert rel.register_world_relations() == first
    plugins.reset()
    assert plugins.get("under/2") is None
    Environment.standing(paper_table_scene(), BODY)  # an environment registers nothing
    assert plugins.get("under/2") is None
    rel.register_world_relations()
    assert plugins.get("under/2") is next(s for s in rel.SPECS if s.key == "under/2")
    assert "within-view-of/2" in SimulatedWorld().relations
    assert "position-of/3" not in {s.key for s in rel.SPECS}  # the solvers' (it searches)
    register_placing_relations()  # as the module's fixture left them, for the tests below


def test_a_relation_without_a_scene_says_so(rel):
    with pytest.raises(NoSceneError, match="`under`: this relation needs a scene: plan with a"):
        rel.under(SimulatedWorld(), "block", "table")


# --- within view --------------------------------------------------------------------------


def test_ahead_is_in_view_and_behind_is_not(rel):
    w = world(panel_scene())
    eye = w.environment.pose.point("eyes")
    assert holds(rel.within_view_of(w, pos(0.5, 0.3, eye[2]), part("eyes")))
    assert not holds(rel.within_view_of(w, pos(-1.0, 0.0, eye[2]), part("eyes")))
    turned = world(panel_scene(), facing=180.0)
    assert holds(rel.within_view_of(turned, pos(-1.0, 0.0, eye[2]), part("eyes")))


def test_the_view_cone_has_a_half_angle_of_60_degrees(rel):
    w = world(Scene())
    eye = w.environment.pose.point("eyes")
    for angle, seen in ((59.9, True), (60.1, False)):
        a = np.radians(angle)
        target = eye + 2.0 * np.array([np.cos(a), 0.0, -np.sin(a)])
        assert holds(rel.within_view_of(w, pos(*target), part("eyes"))) is seen


def test_one_thin_part_blocks_the_view(rel):
    w = world(panel_scene(0.002))
    behind = pos(2.0, 0.0, 1.6)
    assert not holds(rel.within_view_of(w, behind, part("eyes")))
    assert holds(rel.within_view_of(world(Scene()), behind, part("eyes")))
    # The panel itself, named as the target, hides nothing of itself.
    assert holds(rel.within_view_of(w, "panel", part("eyes")))


def test_a_point_on_a_face_is_seen_from_its_side_only(rel):
    w = world(at=(-0.2, 0.0))
    assert holds(rel.within_view_of(w, pos(0.9, 0.0, 0.75), part("eyes")))  # top face
    assert not holds(rel.within_view_of(w, pos(0.9, 0.0, 0.71), part("eyes")))  # underside


def test_the_block_under_the_table_is_hidden_by_the_top(rel):
    w = world()
    assert not holds(rel.within_view_of(w, "block", part("eyes")))
    moved = Scene(
        (
            paper_table_scene().objects[0],
            SceneObject("block", (box("block", "body", (0.06, 0.06, 0.06), (1.3, -0.8, 0.03)),)),
        )
    )
    assert holds(rel.within_view_of(world(moved), "block", part("eyes")))


def test_an_unbound_agent_of_the_viewer_is_bound(rel):
    answers = rel.within_view_of(world(), "table", Struct(PART, (Var(0), "eyes")))
    assert answers == [("table", part("eyes"))]


# --- reach --------------------------------------------------------------------------------


def test_horizontal_reach_on_its_boundary_and_beyond(rel):
    w = world()
    shoulder = w.environment.pose.point("right_shoulder")
    arm = reach.arm_length(BODY, "right_hand")
    edge = pos(shoulder[0] + arm, shoulder[1], 0.0)
    assert holds(rel.within_horizontal_reach(w, edge, part("right_hand")))
    beyond = pos(shoulder[0] + arm + 0.001, shoulder[1], 0.0)
    assert not holds(rel.within_horizontal_reach(w, beyond, part("right_hand")))


def test_an_unbound_hand_is_answered_with_the_hands_that_reach(rel):
    w = world()
    right = pos(0.2, -0.7, 1.0)
    answers = rel.within_horizontal_reach(w, right, Struct(PART, ("ag", Var(0))))
    assert answers == [(right, part("right_hand"))]


def test_comfortable_reach_as_the_body_stands(rel):
    w = world()
    shoulder = w.environment.pose.point("left_shoulder")
    arm = reach.arm_length(BODY, "left_hand")
    assert holds(
        rel.within_comfortable_reach(w, pos(*(shoulder + [0.75 * arm, 0, 0])), part("left_hand"))
    )
    # The block on the floor is out of the comfortable region of the standing figure.
    assert not holds(rel.within_comfortable_reach(w, "block", part("left_hand")))
    with pytest.raises(RelationError, match=r"argument 2 \(Part\) must be one of the parts"):
        rel.within_comfortable_reach(w, "block", part("head"))


def test_a_tall_figure_reaches_what_a_small_one_does_not(rel):
    goal = pos(0.62, -0.155, 1.2)
    small = Environment.standing(Scene(), build_body(percentile=5), "ag")
    tall = Environment.standing(Scene(), build_body(percentile=95), "ag")
    assert not holds(
        rel.within_horizontal_reach(SimulatedWorld(environment=small), goal, part("right_hand"))
    )
    assert holds(
        rel.within_horizontal_reach(SimulatedWorld(environment=tall), goal, part("right_hand"))
    )


# --- objects, hands, walking ---------------------------------------------------------------


def test_goal_position_is_the_bounding_box_centre(rel):
    answers = rel.goal_position_of(world(), Var(0), Var(1))
    assert [(a[0], values(a[1])) for a in answers] == [
        ("table", pytest.approx([1.0, 0.0, 0.375])),
        ("block", pytest.approx([1.0, 0.1, 0.03])),
    ]
    with pytest.raises(RelationError, match="must be an object of the scene, not `blok`; did you"):
        rel.goal_position_of(world(), "blok", Var(0))


@pytest.mark.parametrize(("facing", "hand"), [(0.0, "left_hand"), (180.0, "right_hand")])
def test_the_preferred_hand_is_on_the_goals_side(rel, facing, hand):
    answers = rel.preferred_hand(world(facing=facing), "ag", pos(0.5, 0.6, 1.0), Var(0))
    assert answers[0][2] == hand
    ahead = rel.preferred_hand(world(), Var(0), pos(2.0, 0.0, 1.0), Var(1))
    assert ahead[0][::2] == ("ag", "right_hand")


def test_another_agent_is_an_error(rel):
    with pytest.raises(
        RelationError, match=r"argument 1 \(Agent\) must be the agent `ag`, not `bo`"
    ):
        rel.preferred_hand(world(), "bo", "block", Var(0))


def test_distance_to_walk(rel):
    w = world(Scene())
    assert rel.distance_to_walk(w, "ag", pos(0.3, -0.2, 1.0), Var(0))[0][2] == 0.0
    far = rel.distance_to_walk(w, "ag", pos(4.0, 0.0, 1.0), Var(0))[0][2]
    assert far == pytest.approx(4.0 - reach.reach_ahead(BODY, "right_hand"))


def test_the_frontal_half_space_relation(rel):
    w = world()
    assert holds(rel.in_frontal_half_space(w, pos(0.0, 2.0, 1.0), "ag"))  # on the plane
    assert not holds(rel.in_frontal_half_space(w, pos(-0.5, 0.0, 1.0), "ag"))  # behind
    assert holds(rel.in_frontal_half_space(world(facing=180.0), pos(-0.5, 0.0, 1.0), Var(0)))


# --- functions ----------------------------------------------------------------------------


def test_the_functions_of_rule_1(rel):
    w = world(at=(0.0, 0.0), facing=90.0)
    specs = {s.name: s.implementation for s in rel.SPECS if s.kind == "function"}
    assert values(specs["ground-of"](w, part("pelvis"))) == pytest.approx([0.0, 0.0, 0.0])
    # Rule 1's objective: the forward axis against the ground direction to the goal.
    term = Struct(
        "direction-of", (Struct("ground-of", (part("pelvis"),)), Struct("ground-of", ("block",)))
    )
    cosine = specs["parallel"](w, Struct("forward-axis-of", (part("pelvis"),)), term)
    assert cosine == pytest.approx(0.1 / np.hypot(1.0, 0.1))  # facing +y, the block near +x
    assert specs["distance"](w, pos(0, 0, 0), pos(3, 4, 0)) == pytest.approx(5.0)
    chain = [
        str(a) for a in list_items(specs["chain-between"](w, "shoulder", part("right_hand")))[0]
    ]
    assert "RightForeArm.flexion" in chain and not any(c.startswith("torso") for c in chain)
    # A function term where a position is expected is evaluated.
    assert holds(rel.under(w, Struct("ground-of", ("block",)), "table"))
    with pytest.raises(NoValue, match=r"`direction-of` has no value: \[1, 1, 0\] is where"):
        specs["direction-of"](w, pos(1, 1, 0), pos(1, 1, 0))


# --- degenerate geometry and the reasons a relation gives --------------------------------


def implementation(rel, name: str):
    return next(s.implementation for s in rel.SPECS if s.name == name and s.kind == "relation")


def test_a_direction_between_equal_points_is_no_answer_not_an_error(rel):
    # A goal straight over the pelvis: its ground point is the pelvis's, so there is no
    # direction to turn to (the rules' facing and turning both ask turn-angle with it).
    w = world(at=(0.0, 0.0))
    overhead = Struct(
        "direction-of",
        (Struct("ground-of", (part("pelvis"),)), Struct("ground-of", (pos(0.0, 0.0, 2.0),))),
    )
    assert implementation(rel, "turn-angle")(w, "ag", overhead, Var(0)) == []
    facing = Struct("facing", ("ag", overhead))
    assert POSITION_OF.implementation(w, Var(0), part("left_foot"), facing) == []
    zero = Struct("parallel", (pos(0.0, 0.0, 0.0), pos(1.0, 0.0, 0.0)))
    with pytest.raises(NoValue, match="zero vector"):
        rel.FUNCTIONS["parallel"](w.environment, *zero.args)


def test_vertical_reach_says_how_far_above_the_highest_reach_a_goal_is(rel):
    w = world()
    vertical = implementation(rel, "within-vertical-reach")
    top = reach.highest_reach(BODY, "right_hand")
    assert 2.0 < top < 2.3  # a median man, the arm straight up, on tiptoe
    assert holds(vertical(w, pos(0.5, 0.0, top - 0.01), part("right_hand")))
    assert vertical(w, pos(0.5, 0.0, 3.0), part("right_hand")) == []
    why = vertical.why_not(w, pos(0.5, 0.0, 3.0), part("right_hand"))
    assert why == (
        f"the position [0.500, 0.000, 3.000] at 3.000 m is above the right hand's "
        f"highest reach, {top:.3f} m on tiptoe ({3.0 - top:.3f} m short)"
    )
    # Below the floor no hand reaches either; an object is named by its goal position.
    assert vertical(w, pos(0.5, 0.0, -0.2), part("right_hand")) == []
    assert "is below the floor" in vertical.why_not(w, pos(0.5, 0.0, -0.2), part("right_hand"))
    block = w.environment.object_named("block").centre
    assert vertical.why_not(w, "block", part("right_hand")) is None  # it is within reach
    assert vertical.why_not(w, pos(*block), part("right_hand")) is None


def test_movable_answers_the_objects_that_may_be_picked_up(rel):
    table = paper_table_scene().objects[0]
    block = SceneObject("block", paper_table_scene().objects[1].parts, movable=True)
    w = world(Scene((table, block)))
    movable = implementation(rel, "movable")
    assert movable(w, "block") == [("block",)] and movable(w, "table") == []
    assert movable(w, Var(0)) == [("block",)]
    assert movable.why_not(w, "table") == (
        "the table is not movable (its task file entry says movable = false)"
    )
    assert movable.why_not(w, "block") is None


def test_view_says_what_hides_a_position_or_how_far_off_the_line_of_sight_it_is(rel):
    w = world()  # the paper's table: its top hides what is under it from standing eyes
    view = implementation(rel, "within-view-of")
    under_top = pos(1.0, 0.1, 0.5)
    assert view(w, under_top, part("eyes")) == []
    assert view.why_not(w, under_top, part("eyes")) == (
        "the table top hides the position [1.000, 0.100, 0.500] from the eyes"
    )
    # The block on the floor lies just below the standing view cone.
    assert view.why_not(w, "block", part("eyes")).startswith("the block is 60.3° from the line")
    behind = view.why_not(w, pos(-2.0, 0.0, 1.6), part("eyes"))
    assert behind.startswith("the position [-2.000, 0.000, 1.600] is 178.8° from the line of")


# --- the planner asks -----------------------------------------------------------------------

RULES = """
task find-under(Ag, X): ?under(X, table).
task see(Ag, X): ?within-view-of(X, Ag.eyes).
task approach(Ag, G): ?position-of(P, Ag.pelvis, within-horizontal-reach(G, Ag.Hand)),
    happen(walk(Ag, P), [T0, T1]).
"""


def test_the_planner_asks_the_relations_of_its_world(rel):
    program = compile_text(RULES, "t.rules", use_cache=False)
    planner = Planner(program, world())
    assert planner.plan_task("find-under(ag, X)").bindings == {"X": "block"}
    assert planner.plan_task("see(ag, table)").bindings == {}
    with pytest.raises(PlanFailed, match=r"\?within-view-of\(block, ag.eyes\) has no answer"):
        planner.plan_task("see(ag, block)")
    (walk,) = planner.plan_task("approach(ag, block)").chart
    assert walk.action.name == "walk"
    x, y, _ = values(walk.action.args[1])
    assert abs(y) > 0.4 and 0.0 < x < 1.6  # beside the table, within an arm of the block


def test_an_environment_from_the_paper_task_file(rel):
    task = load_task(Path(__file__).parents[1] / "data" / "tasks" / "paper_table.toml")
    env = Environment.from_task(task)
    assert (env.agent, list(env.ground_position), env.facing_deg) == ("agent", [0.0, 0.0], 0.0)
    w = SimulatedWorld(environment=env)
    assert holds(rel.under(w, "block", "table"))  # cylinder legs, cast through their meshes
    assert not holds(rel.within_view_of(w, "block", Struct(PART, ("agent", "eyes"))))


def test_planning_with_the_relations_but_no_scene_fails_clearly(rel):
    program = compile_text(RULES, "t.rules", use_cache=False)
    with pytest.raises(NoSceneError, match="this relation needs a scene"):
        Planner(program, SimulatedWorld()).plan_task("find-under(ag, X)")
