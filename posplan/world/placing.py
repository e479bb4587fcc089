"""Where a part must be for a condition to hold, as far as the world's geometry answers it,
and how far the body must turn (paper Table 5, §3.2, §2.2 rules 4–6, §4; DESIGN.md §9).

``position-of(-Position, Part, Condition)`` (:mod:`posplan.solvers.placing_relations`, since
its standing places come from the discrete search) answers these conditions from here, each
as candidate positions [m] of the part, best first:

- the pelvis, ``within-comfortable-reach(Goal, Hand, Pivot)`` (pivot the shoulder or the
  pelvis): the pelvis lowered over its ground point, the highest first (lowered as little as
  needed, §2.2 rule 4); about the pelvis the torso may bend forward up to 90°
  (:func:`lowered_pelvis`);
- the eyes, ``within-view-of(Goal, Ag.eyes)``: eye positions from which nothing occludes
  the goal (the view vector is turned there afterwards): the eyes lowered where they are,
  or carried towards it by a bend, the feet fixed (the least eye motion), then placed round
  each of the goal's free sides (:func:`posplan.world.discovery.discover`): one place each
  (:func:`eyes_seeing`);
- a foot, ``supporting(Ag.pelvis, Position)`` / ``facing(Ag, Direction)``: the sole's centre
  on the ground at the figure's natural stance width, under the pelvis at that position
  (facing as now) or under the pelvis as it stands, turned to the direction
  (:func:`feet_under`).

``turn-angle(Agent, Direction, Angle)`` is here too. Limits: the lowered pelvis and the moved
eyes are not checked against collisions of the whole figure (only of the line of sight), and
the lowered body is the standing one translated down (its knees are the positioner's concern).
"""

from __future__ import annotations

from math import atan2, cos, pi, radians, sin

import numpy as np

from posplan.compiler.terms import Struct, Term, Var
from posplan.world import reach
from posplan.world.arguments import (
    NoValue,
    Param,
    RelationError,
    agent,
    parts,
    position,
    vector,
)
from posplan.world.discovery import discover
from posplan.world.environment import Environment
from posplan.world.plan_world import PlanWorld
from posplan.world.planned import environment_of

Answers = list[tuple[Term, ...]]

#: Every condition ``position-of`` answers, as the rules write them.
KNOWN = (
    "Ag.pelvis: within-horizontal-reach(Goal, Ag.Hand), within-comfortable-reach(Goal, "
    "Ag.Hand), within-comfortable-reach(Goal, Ag.Hand, Pivot); Ag.eyes: within-view-of(Goal, "
    "Ag.eyes); Ag.left_foot / Ag.right_foot: supporting(Ag.pelvis, Position), facing(Ag, Dir)"
)
#: How far the pelvis is lowered at each trial [m], and the lowest it goes, as a fraction of
#: its standing height (a deep squat puts the hips about at knee height, ~0.28 of stature).
LOWER_STEP = 0.05
LOWEST_FRACTION = 0.45
#: The forward bends of the torso about the pelvis tried [deg].
BENDS_DEG = tuple(range(0, 91, 10))
#: How the trunk leans forward in a squat, the spine upright [deg]: a lowered pelvis tips
#: forward with the thighs, so the shoulder moves ahead of the hips. Applied once the pelvis
#: is lowered by more than SQUAT_DEPTH [m].
SQUAT_TILTS_DEG = (0, 10, 20, 30, 40)
SQUAT_DEPTH = 0.1
#: Eye heights tried above the floor [m]: from the standing height down to this.
LOWEST_EYES = 0.3
EYE_STEP = 0.05
#: How far the eyes are carried towards the goal by bending, the feet fixed [m]; and the
#: largest such shift, past which a place needs steps (it is answered after those that don't).
BENDS_AHEAD = (0.0, 0.15, 0.3)
EYE_SHIFT = 0.3
#: Horizontal distances from the goal at which the eyes are placed round its free sides [m].
VIEW_DISTANCES = (0.6, 0.9)
#: How far above the eyes the line of sight must be clear too [m], so that a view grazing an
#: edge (lost to the positioner's rounding) does not count.
SIGHT_MARGIN = 0.02
#: Slack when a bound output is checked against the computed value.
MATCH = 1e-6


def lowered_pelvis(env: Environment, condition: Struct) -> list[np.ndarray]:
    goal_t, hand_t, pivot_t = condition.args
    kind = "within-comfortable-reach"
    goal = position(env, Param(kind, "Position", 1), goal_t)
    hands = parts(env, Param(kind, "Part", 2), hand_t, reach.HANDS)
    pivot = pivot_t.args[1] if isinstance(pivot_t, Struct) and len(pivot_t.args) == 2 else None
    if pivot not in ("pelvis", "left_shoulder", "right_shoulder"):
        raise Param(kind, "Pivot", 3).error("ag.pelvis or the hand's shoulder", pivot_t)
    pelvis = env.pose.point("pelvis")
    to_goal = goal[:2] - pelvis[:2]
    if np.hypot(*to_goal) < 1e-9:
        to_goal = reach.forward_axis(env.pose)[:2]
    heading = atan2(to_goal[1], to_goal[0])
    forward = np.array([cos(heading), sin(heading), 0.0])
    left = np.array([-sin(heading), cos(heading), 0.0])
    lowest = LOWEST_FRACTION * float(pelvis[2])
    found: list[np.ndarray] = []
    for z in np.arange(float(pelvis[2]), lowest - 1e-9, -LOWER_STEP):
        at = np.array([pelvis[0], pelvis[1], z])
        for name, _ in hands:
            if pivot.endswith("shoulder") and pivot != f"{reach.side_of(name)}_shoulder":
                continue
            if _reaches(env, at, forward, left, name, goal, pivot == "pelvis"):
                found.append(at)
                break
    return found


def _reaches(
    env: Environment,
    at: np.ndarray,
    forward: np.ndarray,
    left: np.ndarray,
    hand: str,
    goal: np.ndarray,
    bend: bool,
) -> bool:
    """Whether ``goal`` lies in the comfortable shell about the shoulder of ``hand`` with
    the pelvis at ``at`` facing ``forward``, the torso bent forward by one of
    :data:`BENDS_DEG` when ``bend`` (else upright), and in front of the frontal plane.
    """
    body = env.body
    s = reach.neutral_point(body, f"{reach.side_of(hand)}_shoulder")
    s = s - reach.neutral_point(body, "pelvis")
    arm = reach.arm_length(body, hand)
    lo, hi = (f * arm for f in reach.COMFORT_FRACTIONS)
    if float(np.dot(goal - at, forward)) < -reach.TOLERANCE:
        return False
    lowered = float(at[2]) < reach.neutral_point(body, "pelvis")[2] - SQUAT_DEPTH
    for bend_deg in BENDS_DEG if bend else SQUAT_TILTS_DEG if lowered else (0,):
        t = radians(bend_deg)
        ahead, up = s[0] * cos(t) + s[2] * sin(t), s[2] * cos(t) - s[0] * sin(t)
        shoulder = at + ahead * forward + s[1] * left + np.array([0.0, 0.0, up])
        if lo - reach.TOLERANCE <= np.linalg.norm(goal - shoulder) <= hi + reach.TOLERANCE:
            return True
    return False


def eyes_seeing(env: Environment, condition: Struct) -> list[np.ndarray]:
    goal_t, viewer_t = condition.args
    p1 = Param("within-view-of", "Position", 1)
    parts(env, Param("within-view-of", "Viewer", 2), viewer_t, ["eyes"])
    goal = position(env, p1, goal_t)
    ignore = own_parts(env, goal_t, goal)
    eye = env.pose.point("eyes")
    heights = np.arange(float(eye[2]), LOWEST_EYES - 1e-9, -EYE_STEP)
    toward = eye[:2] - goal[:2]
    ahead = -toward / max(float(np.hypot(*toward)), 1e-9)
    # (group, eye position): -1 the feet fixed, k the k-th free side.
    candidates = [(-1, np.array([*(eye[:2] + s * ahead), z])) for s in BENDS_AHEAD for z in heights]
    prefer = (*toward, 0.0) if np.hypot(*toward) > 1e-9 else None
    found = discover(env.scene, goal, ignore=ignore, prefer=prefer)
    for k, sector in enumerate(found.sectors):
        d = np.asarray(sector.direction)
        for r in VIEW_DISTANCES:
            candidates += [(k, np.array([*(goal[:2] + r * d[:2]), z])) for z in heights]
    lift = np.array([0.0, 0.0, SIGHT_MARGIN])
    seen = [
        (k, c)
        for k, c in candidates
        if env.sight.visible(c, goal, ignore) and env.sight.visible(c + lift, goal, ignore)
    ]
    # Feet fixed first (the eyes move about the toes), then the places that need steps.
    seen.sort(
        key=lambda kc: (
            float(np.hypot(*(kc[1][:2] - eye[:2]))) > EYE_SHIFT + 1e-9,
            float(np.linalg.norm(kc[1] - eye)),
        )
    )
    # The best of each group only: the eyes 5 cm lower, or bent 15 cm further, are no new
    # way of seeing the goal (nothing but within-view-of looks at the eyes), and each extra
    # answer multiplies the plans tried when a later goal fails whatever the eyes do (the
    # view is achieved again under Rule 1's holdat(within-view-of(...)), §2.3).
    best: dict[int, np.ndarray] = {}
    for k, c in seen:
        best.setdefault(k, c)
    return list(best.values())


def own_parts(env: Environment, term: Term, point: np.ndarray) -> tuple[str, ...]:
    """The keys of the parts that do not hide a goal from view: the object's it names, or
    those the point [m] lies inside (an object's centre, as goal-position-of gives it).
    """
    return tuple(p.key for p in env.scene.parts if p.object == term or p.holds(point))


def feet_under(env: Environment, foot: str, condition: Struct) -> list[np.ndarray]:
    name = condition.name
    if name == "supporting":
        pel_t, at_t = condition.args
        parts(env, Param("supporting", "Part", 1), pel_t, ["pelvis"])
        ground = position(env, Param("supporting", "Position", 2), at_t)[:2]
        heading = radians(env.facing_deg)
    else:
        who, dir_t = condition.args
        agent(env, Param("facing", "Agent", 1), who)
        d = _direction(env, Param("facing", "Direction", 2), dir_t)
        if d is None:
            return []  # a vertical direction: no facing turns the body to it
        ground, heading = env.ground_position, atan2(d[1], d[0])
    offset = reach.neutral_point(env.body, foot) - reach.neutral_point(env.body, "pelvis")
    c, s = cos(heading), sin(heading)
    xy = ground + np.array([c * offset[0] - s * offset[1], s * offset[0] + c * offset[1]])
    return [np.array([xy[0], xy[1], reach.neutral_point(env.body, foot)[2]])]


def _direction(env: Environment, p: Param, term: Term) -> np.ndarray | None:
    """A horizontal direction argument: a vector, or a position (the direction from the
    pelvis to it); None when it has no horizontal component.
    """
    try:
        d = vector(env, p, term)
    except NoValue:
        return None  # direction-of two equal points: no direction at all
    except RelationError:
        d = position(env, p, term) - env.pose.point("pelvis")
    if not np.hypot(d[0], d[1]) >= 1e-9:
        return None
    return d


def turn_angle(world: PlanWorld, who: Term, direction: Term, out: Term) -> Answers:
    """``turn-angle(Agent, Direction, Angle)``: the signed angle [rad] in (−π, π] about +z
    from the body's forward axis to ``Direction`` (a vector [x, y, z] or a function such as
    direction-of(...); an object or a part stands for the direction from the pelvis to it);
    positive turns left. No answer for a vertical direction; with ``Angle`` bound, whether
    it is that angle (within 1e-6 rad).
    """
    env = environment_of(world, "turn-angle")
    name = agent(env, Param("turn-angle", "Agent", 1), who)
    d = _direction(env, Param("turn-angle", "Direction", 2), direction)
    if d is None:
        return []
    f = reach.forward_axis(env.pose)
    angle = atan2(f[0] * d[1] - f[1] * d[0], f[0] * d[0] + f[1] * d[1])
    angle = pi if angle <= -pi + 1e-12 else angle
    if isinstance(out, Var):
        return [(name, direction, float(angle))]
    if not isinstance(out, int | float) or isinstance(out, bool):
        raise Param("turn-angle", "Angle", 3).error("a number [rad]", out)
    return [(name, direction, out)] if abs(float(out) - angle) <= MATCH else []
