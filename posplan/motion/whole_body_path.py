"""A joint-space path of the whole figure with its feet planted (paper §3.2: the fall-back to
"a full-fledged robot motion planner, e.g., a path planner (Ching 1991) that finds a sequence
of postures that satisfy ... collision avoidance constraints"; §3.3: the centre of mass over
the support polygon of the standing feet).

The last motions of a reach under a table bend the whole figure: the pelvis goes down, the
torso forward, the head under the table's edge, the hand to the object. A path over one chain
cannot do that, so :func:`plan_whole_body_path` searches over every parameter of the figure
but the fingers' and the toes' (the pelvis's six, the legs', the spine's, the neck's, both
arms'), from the last good posture to a goal posture (the key posture the planner computed,
which is balanced and clear, or one solved where the feet stand now,
:mod:`posplan.motion.path_goal`), with the standing feet as constraints:

- **Feet planted, hips over them.** Every configuration ``x`` the search visits is
  projected onto the feet fixed and the centre of mass the least margin it needs there
  inside the support (:class:`FeetProjection`): a few Gauss–Newton steps of the feet's
  constraint rows and the support's edges over the pelvis and the legs
  (:mod:`posplan.motion.feet_projection`), as a person bending forward puts the hips back.
  A configuration whose projection does not converge or leaves the joint limits is not
  free.
- **Balanced and clear.** The projected posture keeps its centre of mass
  :data:`BALANCE_MARGIN` [m] inside the support polygon of the standing feet and every
  capsule (the fingers left out, the grasp's contact left out by the field)
  :data:`CLEARANCE` [m] from the scene. The start is taken as it is (a frame execution
  already took, kept as the frames keep theirs), and the goal needs only the frames'
  margins (:data:`END_BALANCE`, :data:`END_CLEARANCE`): near an end, within
  :data:`RAMP_SECONDS` of it at the allowed speeds, the least margins rise from the end's own
  to the full ones.
- **Straight first.** The straight edge in joint space (projected) is tried first, then
  RRT-Connect (:func:`~posplan.motion.joint_path.plan_joint_path`) in the box the start and
  the goal span, widened by :data:`PAD`; its path is shortened by random shortcuts.
- **Timed by the joints' speeds.** The projected path is sampled every
  :data:`~posplan.motion.joint_path.plan_joint_path` resolution; its length is counted in
  seconds of each parameter at its allowed speed (the least of :data:`SPEED_SHARE` of the
  published peak, :mod:`posplan.body.joint_speeds`, and an everyday :data:`EVERYDAY` speed),
  and a minimum-jerk profile over :data:`PEAK_RATIO` times that length keeps every
  parameter within its allowed speed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from posplan.body import Body, Pose
from posplan.body.balance import margin
from posplan.motion.feet_projection import BALANCE_SLACK, FeetProjection
from posplan.motion.frame_solve import FRAME_CLEARANCE, MOVING_MARGIN
from posplan.motion.joint_path import JointPathError, plan_joint_path, posture_clearance
from posplan.motion.profiles import minimum_jerk
from posplan.solvers.goals import CapsuleField

__all__ = [
    "WholeBodyPath",
    "figure_params",
    "plan_whole_body_path",
]

#: The centre of mass's least margin [m] inside the support polygon on the path (above the
#: frame positioner's 5 mm, so that the executed frames keep the path's postures).
BALANCE_MARGIN = 0.007
#: Every capsule's least clearance [m] from the scene on the path (above the frame
#: positioner's 5 mm).
CLEARANCE = 0.008
#: The least balance margin and clearance [m] of a goal posture: the frames' own (the
#: goal is solved as a frame is), less what planting its feet again may cost.
END_BALANCE, END_CLEARANCE = MOVING_MARGIN - 5e-4, FRAME_CLEARANCE - 5e-4
#: The time [s] at the allowed speeds over which the least margins a posture on the path must
#: keep rise from an end's own (the start is a frame already taken) to the full ones.
RAMP_SECONDS = 0.25
#: How far beyond the start and the goal the search's box reaches: [rad] for a rotation,
#: [m] for the pelvis's translation.
PAD, PAD_TRANSLATION = 0.35, 0.12
#: The share of the published peak speed a path's joint may reach, and the everyday speed
#: [rad/s] ([m/s] for the pelvis's translation) no joint of it exceeds.
SPEED_SHARE, EVERYDAY, EVERYDAY_TRANSLATION = 0.6, 1.2, 0.4
#: A minimum-jerk profile's peak rate over its mean (15/8).
PEAK_RATIO = 1.875
#: The shortest time [s] a path takes.
SHORTEST = 0.5
#: The staged ways tried after the straight edge, before the search: the groups of
#: parameters that go to their goal values first, stage by stage (the rest go last): down
#: first and then forward under an edge, or back out first and then up.
STAGES = (
    (("legs",),),
    (("legs", "trunk"),),
    (("legs",), ("trunk",)),
    (("arms", "neck"),),
    (("arms", "neck", "trunk"),),
    (("arms", "neck"), ("trunk",)),
)
#: The spacing (max-norm, [rad] or [m]) of the edge checks and of the timed samples.
RESOLUTION = 0.02
#: The search's spacing (as fine: at twice it, a hand swept through a table top between two
#: checks; its path is checked again at :data:`RESOLUTION` against the frames' margins), and
#: the spread of its samples about the straight way, as a share of the box.
SEARCH_RESOLUTION, TUBE = 0.02, 0.25

_FINGERS = ("Index", "Middle", "Ring", "Pinky", "Thumb")
_TRANSLATIONS = ("Hips.x", "Hips.y", "Hips.z")


def figure_params(body: Body) -> list[int]:
    """The indices of the parameters a whole-figure path moves: all but the fingers' and the
    toes' (the feet stay flat where they stand).
    """
    out = []
    for i, p in enumerate(body.params):
        joint = p.name.split(".")[0]
        if "ToeBase" in joint or any(f in joint for f in _FINGERS):
            continue
        out.append(i)
    return out


@dataclass(frozen=True)
class WholeBodyPath:
    """A whole-figure path: the parameters ``params`` it moves, its projected postures
    ``postures`` (k, n) sampled at most :data:`RESOLUTION` apart, start first and goal last,
    and ``elapsed`` (k,) the time [s] each sample is reached at the allowed speeds; its
    ``duration`` [s] under a minimum-jerk profile; how it was found (``straight`` or
    ``rrt-connect``), the tree nodes, the free-checks, the wall time [s].
    """

    params: tuple[int, ...]
    postures: np.ndarray
    elapsed: np.ndarray
    duration: float
    way: str
    samples: int
    checks: int
    seconds: float
    plant: Callable[[np.ndarray], np.ndarray | None]

    def values(self, tau: float) -> np.ndarray:
        """The path's parameters at the share ``tau`` ∈ [0, 1] of its duration (minimum
        jerk along the timed length), the feet planted.
        """
        s = minimum_jerk(float(np.clip(tau, 0.0, 1.0)))
        at = s * float(self.elapsed[-1])
        x = np.array([np.interp(at, self.elapsed, col) for col in self.postures.T])
        planted = self.plant(x)
        return x if planted is None else planted


def plan_whole_body_path(
    body: Body,
    start_q: np.ndarray,
    goal_q: np.ndarray,
    field: CapsuleField | None,
    polygon: np.ndarray,
    peaks: np.ndarray,
    *,
    anchors: Mapping[str, np.ndarray] | None = None,
    seed: int = 0,
    max_seconds: float = 3.0,
) -> WholeBodyPath | None:
    """A path of the whole figure (module docstring) from posture ``start_q`` to ``goal_q``
    (the goal's feet planted where the start's stand, or at ``anchors``), balanced over
    ``polygon`` (k, 2) [m] and clear of the scene by ``field``, timed by the parameters'
    ``peaks`` [rad/s]; None when no path was found within ``max_seconds`` [s]. Raises
    :class:`~posplan.motion.joint_path.JointPathError` naming why when the start's feet or
    the goal's cannot be planted, or the goal keeps less than the frames' margins.
    """
    params = figure_params(body)
    start_q = np.asarray(start_q, dtype=float)
    poly = np.asarray(polygon, dtype=float)
    project = FeetProjection(body, start_q, params, anchors, poly)
    goal_x = np.asarray(goal_q, dtype=float)[params]
    least = (
        (lambda x: math.inf) if field is None else posture_clearance(body, start_q, params, field)
    )
    rate = _allowed_speeds(body, params, peaks)

    def measured(planted: np.ndarray) -> tuple[float, float]:
        com = Pose(body, project.posture(planted), hands=False).com()
        return margin(com[:2], poly), least(planted)

    # A frame's or a solved posture may lie a hair outside a limit: the ends start inside.
    start_x = project(np.clip(start_q[params], project.lower, project.upper))
    goal_x = np.clip(goal_x, project.lower, project.upper)
    if start_x is None:
        raise JointPathError("the start posture's feet cannot be planted where they stand")
    planted_goal = project(goal_x)
    if planted_goal is None:
        raise JointPathError("the goal posture is not on a free path: its feet cannot be planted")
    ramps = [(start_x, *measured(start_x)), (planted_goal, *measured(planted_goal))]
    _, goal_balance, goal_clearance = ramps[1]
    if goal_balance < END_BALANCE or goal_clearance < END_CLEARANCE:
        raise JointPathError(
            "the goal posture is not on a free path: "
            + _shortfall(goal_balance, goal_clearance, END_BALANCE, END_CLEARANCE)
        )

    def needs(x: np.ndarray) -> tuple[float, float]:
        """The least balance margin and clearance [m] a posture near ``x`` must keep."""
        need_balance, need_clearance = BALANCE_MARGIN, CLEARANCE
        for end, own_balance, own_clearance in ramps:  # the ends as they are, then the full
            share = min(1.0, float(np.max(np.abs(x - end) / rate)) / RAMP_SECONDS)
            need_balance = min(need_balance, own_balance + share * (BALANCE_MARGIN - own_balance))
            need_clearance = min(
                need_clearance, own_clearance + share * (CLEARANCE - own_clearance)
            )
        return need_balance, need_clearance

    def plant(x: np.ndarray) -> np.ndarray | None:
        """``x`` with the feet planted and the centre of mass kept in (or None)."""
        return project(x, needs(x)[0])

    def why_not(x: np.ndarray, fine: bool = False) -> str:
        planted = plant(x)
        if planted is None:
            return "its feet cannot stay where they stand within the joint limits and balance"
        balance, clearance = measured(planted)
        need_balance, need_clearance = needs(x)
        if fine:  # between the search's checks: the frames' margins
            need_balance, need_clearance = (
                min(need_balance, END_BALANCE),
                min(need_clearance, END_CLEARANCE),
            )
        return _shortfall(balance, clearance, need_balance - BALANCE_SLACK, need_clearance - 1e-9)

    lower, upper = _box(body, params, project, start_x, planted_goal)
    began = time.perf_counter()
    staged = _staged(body, params, start_x, planted_goal, lower, upper, lambda x: not why_not(x))
    if staged is not None:
        waypoints, way, samples, checks = staged
    else:
        path = plan_joint_path(
            start_x,
            planted_goal,
            lower,
            upper,
            lambda x: not why_not(x),
            seed=seed,
            step=0.3,
            max_samples=1500,
            max_seconds=max(0.1, max_seconds - (time.perf_counter() - began)),
            resolution=SEARCH_RESOLUTION,
            sampler=_tube(start_x, planted_goal, upper - lower),
        )
        if path is None:
            return None
        waypoints, way, samples, checks = path.waypoints, "rrt-connect", path.samples, path.checks
    postures = _samples(waypoints, plant)
    if any(why_not(x, fine=True) for x in postures[1:-1]):  # the search's edges, finer
        return None
    legs = np.max(np.abs(np.diff(postures, axis=0)) / rate, axis=1)
    elapsed = np.concatenate([[0.0], np.cumsum(legs)])
    duration = max(SHORTEST, PEAK_RATIO * float(elapsed[-1]))
    postures.setflags(write=False)
    elapsed.setflags(write=False)
    return WholeBodyPath(
        tuple(params),
        postures,
        elapsed,
        duration,
        way,
        samples,
        checks,
        time.perf_counter() - began,
        plant,
    )


def _shortfall(balance: float, clearance: float, need_balance: float, need_clearance: float) -> str:
    """What of the balance ``balance`` and the clearance ``clearance`` [m] falls short of
    what is needed, in words ("" when neither does).
    """
    if balance < need_balance:
        return f"its centre of mass is {1e3 * balance:.1f} mm inside the support"
    if clearance < need_clearance:
        return f"a capsule comes within {1e3 * clearance:.1f} mm of the scene"
    return ""


def _staged(
    body: Body,
    params: list[int],
    a: np.ndarray,
    b: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    is_free: Callable[[np.ndarray], bool],
) -> tuple[np.ndarray, str, int, int] | None:
    """The first of the straight edge and the staged ways (:data:`STAGES`: one group of
    parameters goes to the goal first, then the next) whose every edge is free: its
    waypoints, its name, 0 tree nodes and the checks it took; None when none is.
    """
    group = [_group(body.params[i].name) for i in params]
    checks = 0
    for stages in ((), *STAGES):
        points, x = [a], a.copy()
        for stage in stages:
            mask = np.array([g in stage for g in group])
            x = np.where(mask, b, x)
            points.append(x)
        points.append(b)
        ok = True
        for p, q in zip(points[:-1], points[1:]):
            if np.array_equal(p, q):
                continue
            try:
                edge = plan_joint_path(p, q, lower, upper, is_free, max_samples=0, shortcuts=0)
            except JointPathError:
                edge = None
            checks += 1 + math.ceil(float(np.max(np.abs(q - p))) / RESOLUTION)
            if edge is None:
                ok = False
                break
        if ok:
            name = (
                "straight"
                if not stages
                else "staged: " + ", then ".join("+".join(s) for s in stages)
            )
            kept = [points[0]] + [
                q for p, q in zip(points[:-1], points[1:]) if not np.array_equal(p, q)
            ]
            return np.array(kept), name, 0, checks
    return None


def _tube(
    a: np.ndarray, b: np.ndarray, span: np.ndarray
) -> Callable[[np.random.Generator], np.ndarray]:
    """Samples about the straight way from ``a`` to ``b``: a uniform point of it moved by a
    normal spread of :data:`TUBE` of the box's ``span`` in each parameter (in many
    dimensions a uniform sample of the box lies far from any way a person would take).
    """

    def draw(rng: np.random.Generator) -> np.ndarray:
        return a + rng.uniform() * (b - a) + rng.normal(0.0, TUBE, len(a)) * span

    return draw


def _group(name: str) -> str:
    """The group of the parameter ``name`` for the staged ways."""
    joint = name.split(".")[0]
    if joint == "Hips" or joint.endswith(("UpLeg", "Leg", "Foot")):
        return "legs"
    if joint == "torso":
        return "trunk"
    if joint == "neck":
        return "neck"
    return "arms"


def _allowed_speeds(body: Body, params: list[int], peaks: np.ndarray) -> np.ndarray:
    """Each path parameter's allowed speed [rad/s] ([m/s] for the pelvis's translations):
    the least of :data:`SPEED_SHARE` of its published peak and the everyday speed.
    """
    out = []
    for i in params:
        everyday = EVERYDAY_TRANSLATION if body.params[i].name in _TRANSLATIONS else EVERYDAY
        out.append(min(SPEED_SHARE * float(peaks[i]), everyday))
    return np.array(out)


def _box(
    body: Body, params: list[int], project: FeetProjection, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The search's box: the span of ``a`` and ``b`` widened by :data:`PAD` (the pelvis's
    translations by :data:`PAD_TRANSLATION`), within the joint limits.
    """
    pad = np.array(
        [PAD_TRANSLATION if body.params[i].name in _TRANSLATIONS else PAD for i in params]
    )
    lower = np.maximum(project.lower, np.minimum(a, b) - pad)
    upper = np.minimum(project.upper, np.maximum(a, b) + pad)
    return lower, np.maximum(upper, lower)


def _samples(waypoints: np.ndarray, plant: Callable[[np.ndarray], np.ndarray | None]) -> np.ndarray:
    """The path's edges sampled at most :data:`RESOLUTION` apart (max-norm), each sample
    planted as the search checked it, ends included.
    """
    out = [waypoints[0]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        m = max(1, math.ceil(float(np.max(np.abs(b - a))) / RESOLUTION))
        for k in range(1, m + 1):
            x = a + (b - a) * (k / m)
            planted = plant(x)
            out.append(x if planted is None else planted)
    return np.array(out)
