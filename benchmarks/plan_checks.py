"""Physics checks of a plan's key postures, written apart from the planner (issue 14, "What
every plan must show"; paper §3.3: both feet on the ground plane, the centre of mass over
them; §3.2: the hand at its goal, the body clear of the scene).

The checks read only ``plan.json`` (the key postures' parameters, the motions) and the task
file: the figure is rebuilt from the task's ``[agent]`` with :mod:`posplan.body` and turned
into capsules (:func:`posplan.body.geometry.world_capsules`); the scene's parts are read by
:mod:`scene_shapes`; distances, the support polygon and the margins are computed here. At every
key posture:

- **hand**: at the end of the grasping hand's reach, the hand (its palm's capsule) within
  :data:`HAND_TOLERANCE` of the object or in it (a large box is held at a side, not at its
  middle, which is the motion's target), and that target on the object;
- **collision**: no capsule deeper than :data:`PENETRATION` inside a part or the floor, except
  the grasping hand's palm in the grasped object, and in the support just under it (or the
  floor) by at most the hand's thickness (twice its capsule's radius, about 5.4 cm); the
  grasping forearm's wrist end may touch the grasped object by as much. The fingers are left
  out: the key postures hold them at rest, straight on from the palm, as the planner's
  figure (which has none) leaves them;
- **soles**: each foot's forefoot on the ground (within :data:`CONTACT`; the heels may rise on
  tiptoe) and no sole below it;
- **walks**: each walk ends where a person can walk to (:mod:`ground_routes`);
- **balance**: the centre of mass projected at least :data:`MARGIN` inside the support
  polygon, the convex hull of the sole corners that touch the ground.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from ground_routes import reachable
from scene_shapes import Solid, agent_entry, read_solids
from scipy.spatial import ConvexHull, QhullError

#: The grip point's largest distance from its target [m].
HAND_TOLERANCE = 0.01
#: The deepest a capsule may be inside a part it must not touch [m].
PENETRATION = 0.005
#: A sole point this close to the floor touches it [m].
CONTACT = 0.01
#: The least distance of the centre of mass inside the support polygon [m].
MARGIN = 0.03
#: The heel's breadth as a share of the foot's: the figure's sole is a rectangle of the
#: foot's breadth, as the planner's is. A real heel is narrower (ANSUR II heel breadth about
#: 0.7 of the foot breadth), which takes up to about 1 cm off a margin at a heel corner.
HEEL_SHARE = 1.0
#: The spacing of the points sampled along a capsule's axis [m].
SAMPLE = 0.004
#: The finger capsules' name endings: left out, as the planner's figure leaves them out
#: (its key postures hold the fingers at rest, so the checks judge the palm, not the fingers).
FINGERS_END = tuple(
    f"{f}{k}" for f in ("thumb", "index", "middle", "ring", "pinky") for k in (1, 2, 3)
)


@dataclass
class Report:
    """What the checks found in one plan: the problems (empty when it passes), the balance
    margin [m] of each key posture, and for each key posture that reports comfort whether
    every joint is in its comfortable range except those the task needs.
    """

    problems: list[str] = field(default_factory=list)
    margins: list[float] = field(default_factory=list)
    comfortable: list[bool] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


def figure(agent: dict[str, Any]) -> Any:
    from posplan.body import build_body

    return build_body(
        agent.get("stature"), agent.get("mass"), agent.get("sex", "male"), agent.get("percentile")
    )


def pose_of(body: Any, posture: dict[str, float]) -> Any:
    """The figure in a key posture (parameters by name; a missing one at its neutral value)."""
    from posplan.body import Pose

    q = body.neutral().copy()
    for i, p in enumerate(body.params):
        q[i] = posture.get(p.name, q[i])
    return Pose(body, q)


def capsules_of(pose: Any) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    from posplan.body.geometry import capsules, world_capsules

    a, b, r = world_capsules(pose)
    return [c.name for c in capsules(pose.body)][: len(r)], a, b, r


def depth_in(a: np.ndarray, b: np.ndarray, r: float, solid: Solid, near: float = 0.05) -> float:
    """How deep [m] a capsule reaches inside a solid (negative: its clearance, reported as
    ``-near`` when the boxes round the two are further apart than ``near`` [m]).
    """
    lo, hi = np.minimum(a, b) - r, np.maximum(a, b) + r
    if np.any(lo > solid.bounds[1] + near) or np.any(hi < solid.bounds[0] - near):
        return -near
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / SAMPLE)) + 1)
    points = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    return float(np.max(r - solid.sdf(points)))


def sole_corners(pose: Any, side: str) -> tuple[np.ndarray, np.ndarray]:
    """A foot's sole corners in the world [m]: (heel and ball on the foot's frame, ball and
    toe tip on the toes' frame), each (4 × 3), medial and lateral.
    """
    body = pose.body
    s = side.capitalize()
    foot, toes = body.joint_index[f"{s}Foot"], body.joint_index[f"{s}ToeBase"]
    neutral = body.neutral_positions
    half = body.measures.height("foot_breadth") / 2
    heel = neutral[foot] + body.points[f"{side}_heel"].offset
    tip = neutral[toes] + body.points[f"{side}_toes"].offset
    ball = np.array([neutral[toes][0], neutral[toes][1], 0.0])

    def on(joint: int, at: np.ndarray, width: float) -> np.ndarray:
        across = np.array([0.0, width, 0.0])
        return np.array(
            [pose.local_point(joint, at - neutral[joint] + d) for d in (across, -across)]
        )

    rear = np.vstack([on(foot, heel, HEEL_SHARE * half), on(foot, ball, half)])
    front = np.vstack([on(toes, ball, half), on(toes, tip, half)])
    return rear, front


def margin(point: np.ndarray, polygon: np.ndarray) -> float:
    """Signed distance [m] of a ground point from the boundary of the convex hull of
    ``polygon`` (k × 2): positive inside, negative outside.
    """
    try:
        hull = ConvexHull(polygon)
    except (QhullError, ValueError):
        return -1.0  # no support polygon: the feet touch the floor at a line or not at all
    eq = hull.equations  # n·x + c <= 0 inside, n outward and unit
    inside = eq[:, :2] @ point + eq[:, 2]
    if np.all(inside <= 0.0):
        return float(-inside.max())
    corners = polygon[hull.vertices]
    best = np.inf
    for p, q in zip(corners, np.roll(corners, -1, axis=0)):
        t = np.clip(np.dot(point - p, q - p) / max(np.dot(q - p, q - p), 1e-12), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(point - (p + t * (q - p)))))
    return -best


GRASP = re.compile(r"grasp\(\s*[^,]+,\s*[\w-]+\.(left_hand|right_hand)\s*,\s*([\w-]+)")
#: A move of a hand to a point; a move execution replanned in joint space says so after it.
_MOVE = re.compile(
    r"move\(.*,\s*[\w-]+\.(left_hand|right_hand)\s*,\s*\[([^\]]+)\]\)(?:\s*\(joint space\))?\s*$"
)


def target_of(motion: dict[str, Any]) -> tuple[str, np.ndarray] | None:
    """(hand, target [m]) of a motion that moves a hand to a point, else None."""
    m = _MOVE.search(motion.get("action", ""))
    if motion.get("primitive") != "move" or m is None:
        return None
    t = motion.get("target")
    if isinstance(t, dict):
        t = next((t[k] for k in ("position", "point", "xyz") if k in t), None)
    if isinstance(t, list) and len(t) == 3 and all(isinstance(v, int | float) for v in t):
        return m[1], np.array(t, dtype=float)
    return m[1], np.array([float(v) for v in m[2].split(",")])


def _names(value: Any) -> set[str]:
    return set(value) if isinstance(value, list | dict) else set()


def check_plan(doc: dict[str, Any], task_path: str | Path, item: str) -> Report:
    """Check every key posture of a successful plan of picking up ``item``."""
    report = Report()
    solids = read_solids(task_path)
    body = figure(agent_entry(task_path))
    motions = doc.get("motions") or []
    grasps = [
        g
        for m in motions
        if m.get("primitive") == "grasp"
        for g in [GRASP.search(m["action"])]
        if g
    ]
    grasp = next((g for g in grasps if g[2] == item), None)
    if grasp is None:
        report.problems.append(f"the plan has no grasp of the {item}")
        return report
    hand = grasp[1]
    side = hand.split("_")[0]
    start = next(m["start"] for m in motions if m.get("primitive") == "grasp")
    reaches = [
        (m["end"], t[1])
        for m in motions
        if (t := target_of(m)) and t[0] == hand and m["end"] <= start + 1e-9
    ]
    held = {f"{side}_hand"}
    item_solids = [s for s in solids if s.obj == item]
    support = supports(item_solids, solids)
    frames = doc.get("keyframes") or []
    if not reaches:
        report.problems.append(f"no motion of the {hand} to a point before the grasp")
    elif not any(abs(k["time"] - reaches[-1][0]) < 1e-6 for k in frames):
        report.problems.append(f"no key posture at the end of the {hand}'s reach")
    if frames:
        report.problems += walks(motions, np.asarray(frames[0]["points"]["pelvis"]), solids, item)
    for i, frame in enumerate(frames):
        pose = pose_of(body, frame["posture"])
        where = f"key posture {i} (t = {frame['time']:.1f} s)"
        report.problems += consistency(pose, frame, where)
        for end, target in reaches[-1:]:
            if abs(frame["time"] - end) < 1e-6:
                report.problems += hand_at(pose, hand, target, item_solids, where)
        report.problems += collisions(pose, solids, item, support, held, where)
        soles, m = feet(pose, where)
        report.problems += soles
        report.margins.append(m)
        if m < MARGIN - 0.0005:  # 3 cm to the millimetre
            report.problems.append(
                f"{where}: centre of mass {m * 100:.1f} cm inside the support polygon"
            )
        comfort = frame.get("comfort")
        if isinstance(comfort, dict):
            report.comfortable.append(
                _names(comfort.get("outside")) <= _names(comfort.get("needed"))
            )
    return report


def supports(item: list[Solid], solids: list[Solid]) -> set[str]:
    """The parts (and the floor) just under the item: within 1 cm of its underside's middle."""
    if not item:
        return set()
    lo = np.min([s.bounds[0] for s in item], axis=0)
    hi = np.max([s.bounds[1] for s in item], axis=0)
    probe = np.array([[(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] - 0.005]])
    return {s.label for s in solids if s not in item and s.sdf(probe)[0] <= 0.01}


def consistency(pose: Any, frame: dict[str, Any], where: str) -> list[str]:
    """The posture rebuilt here puts the reported control points where plan.json says."""
    worst, name = 0.0, ""
    for k, p in frame.get("points", {}).items():
        if k in ("pelvis", "left_hand", "right_hand", "com", "head"):
            d = float(np.linalg.norm(pose.point(k) - np.asarray(p)))
            worst, name = max((worst, name), (d, k))
    if worst > 0.002:
        return [f"{where}: its {name} is {worst * 1000:.0f} mm from where its posture puts it"]
    return []


def hand_at(pose: Any, hand: str, target: np.ndarray, item: list[Solid], where: str) -> list[str]:
    """The hand at the object: its capsule (the palm, whose axis holds the grip point) within
    :data:`HAND_TOLERANCE` of the object's surface or in it, as a palm laid on a box's side
    holds it; and the motion's target (for a large box its middle) on the object.
    """
    out = []
    name = item[0].obj if item else "object"
    names, a, b, r = capsules_of(pose)
    k = names.index(hand)
    gap = -max((depth_in(a[k], b[k], float(r[k]), s, np.inf) for s in item), default=-np.inf)
    if gap > HAND_TOLERANCE:
        out.append(f"{where}: the {hand} is {gap * 100:.1f} cm from the {name}")
    on = min((float(s.sdf(target[None])[0]) for s in item), default=np.inf)
    if on > HAND_TOLERANCE:
        out.append(f"{where}: the {hand}'s target is {on * 100:.1f} cm off the {name}")
    return out


def collisions(
    pose: Any, solids: list[Solid], item: str, support: set[str], held: set[str], where: str
) -> list[str]:
    names, a, b, r = capsules_of(pose)
    thickness = 2 * max(float(r[k]) for k, n in enumerate(names) if n.endswith("_hand"))
    worst: dict[str, tuple[float, str]] = {}
    wrist = {n.replace("_hand", "_forearm") for n in held}
    for k, name in enumerate(names):
        if name.endswith(FINGERS_END):
            continue
        for s in solids:
            allowed = PENETRATION
            if name in held and s.obj == item:
                continue
            if (name in held and s.label in support) or (name in wrist and s.obj == item):
                allowed = thickness
            depth = depth_in(a[k], b[k], float(r[k]), s)
            if depth > allowed and depth - allowed > worst.get(name, (0.0, ""))[0]:
                worst[name] = (depth - allowed, f"{name} {depth * 100:.1f} cm inside {s.label}")
    return [f"{where}: {text}" for _, text in sorted(worst.values(), reverse=True)[:3]]


_WALK = re.compile(r"walk\(\s*[^,]+,\s*\[([^\]]+)\]\)")


def walks(motions: list[dict[str, Any]], start: np.ndarray, solids: list[Solid], item: str):
    """Each walk's destination can be walked to from where the last one ended
    (:func:`ground_routes.reachable`; the route is the locomotion's, not a straight line).
    """
    out, here = [], start[:2]
    scene = [s for s in solids if s.obj not in (item, "floor")]
    for m in motions:
        found = _WALK.search(m.get("action", "")) if m.get("primitive") == "walk" else None
        if found is None:
            continue
        there = np.array([float(v) for v in found[1].split(",")][:2])
        if not reachable(here, there, scene):
            out.append(f"no way on foot to the walk's end ({there[0]:.2f}, {there[1]:.2f})")
        here = there
    return out


def feet(pose: Any, where: str) -> tuple[list[str], float]:
    """Problems with the soles, and the balance margin [m]."""
    out, touching = [], []
    for side in ("left", "right"):
        rear, front = sole_corners(pose, side)
        corners = np.vstack([rear, front])
        if np.max(np.abs(front[:, 2])) > CONTACT:
            out.append(
                f"{where}: the {side} forefoot is {np.max(front[:, 2]) * 100:.1f} cm off the floor"
            )
        if np.min(corners[:, 2]) < -CONTACT:
            out.append(
                f"{where}: the {side} sole is {-np.min(corners[:, 2]) * 100:.1f} cm below the floor"
            )
        touching.append(corners[np.abs(corners[:, 2]) <= CONTACT][:, :2])
    com = np.asarray(pose.com())[:2]
    return out, margin(com, np.vstack(touching))
