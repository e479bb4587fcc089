"""Physics checks of an executed motion, written apart from the planner and the executor
(issue 15, "Tests"; paper §3.1: execution watches the running motions for collisions and for
goals no longer fulfilled; §3.3: the feet on the ground, the centre of mass over them).

The checks read only ``plan.json`` (its ``"execution"`` block: every frame's posture, named
points and standing feet, and the chart as executed; its planned ``"motions"``) and the task
file. The figure, its capsules, the scene's solids, the soles and the support polygon are
those of :mod:`plan_checks`, which judges key postures; here every frame is judged:

- **consistency**: frames one per 1/fps from 0 to the duration, and each frame's points where
  its posture puts them, to :data:`CONSISTENT`;
- **collision**: :func:`plan_checks.collisions` at every frame, the grasping hand's allowances
  (its palm in the object, in the support under it, the wrist's end at the object) from the
  start of its reach on; before the grasp the palm reaches no deeper into the object than it
  is at the grasp instant. From the grasp on, the object is where the frame's ``"held"``
  carries it (a rigid motion from where the scene puts it: its bounding box's centre now,
  and its rotation since); the least clearance leaves out the fingers, the grasp contact
  and the soles on the floor;
- **foot slide**, **balance**, **joint speeds**: :mod:`frame_physics`;
- **hand**: at the end of the grasping hand's reach and at the last frame,
  :func:`plan_checks.hand_at` (the palm within 1 cm of the object, the target on it);
- **order**: the executed chart's planned primitives in the planned order, none missing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np
from frame_physics import balance, foot_slides, speeds
from plan_checks import (
    FINGERS_END,
    GRASP,
    PENETRATION,
    capsules_of,
    collisions,
    depth_in,
    figure,
    hand_at,
    pose_of,
    supports,
    target_of,
)
from scene_shapes import Solid, agent_entry, read_solids
from scipy.spatial.transform import Rotation

#: The farthest a frame's named point may be from where its posture puts it [m].
CONSISTENT = 0.0001
#: Clearances are measured out to this distance [m]; further is reported as this.
NEAR = 0.05
EPS = 1e-6
#: The capsules that stand on the floor.
SOLES = ("_foot", "_toes")


@dataclass
class MotionReport:
    """What the checks found in one executed motion: the problems (empty when it passes) and
    the worst figures over all frames: the foot slide [m], the least clearance [m] (at most
    :data:`NEAR`), the least balance margin [m], and the fastest parameter with its speed as
    a share of its peak.
    """

    problems: list[str] = field(default_factory=list)
    frames: int = 0
    worst_slide: float = 0.0
    least_clearance: float = NEAR
    least_margin: float = np.inf
    fastest: tuple[str, float] = ("", 0.0)

    @property
    def ok(self) -> bool:
        return not self.problems

    def figures(self) -> dict[str, Any]:
        """The worst figures rounded for a reader: millimetres to a tenth, the speed share
        to a thousandth.
        """
        return {
            "frames": self.frames,
            "worst_foot_slide_mm": round(self.worst_slide * 1000, 1),
            "least_clearance_mm": round(self.least_clearance * 1000, 1),
            "least_balance_margin_mm": round(float(self.least_margin) * 1000, 1),
            "fastest_joint": self.fastest[0],
            "fastest_joint_share_of_peak": round(self.fastest[1], 3),
        }


@dataclass(frozen=True)
class _Grasp:
    """The grasp of the item in the executed chart: the hand, when its reach starts and ends
    [s], the reach's target [m], and when the grasp starts [s].
    """

    hand: str
    reach_start: float
    reach_end: float
    target: np.ndarray | None
    start: float


@dataclass(frozen=True)
class _Scene:
    """What every frame is judged against: the solids, the item's and its support's, the
    centre of the item's bounding box [m], its grasp, and the palm's depth in the item at
    the grasp instant [m].
    """

    solids: list[Solid]
    item: str
    item_solids: list[Solid]
    support: set[str]
    centre: np.ndarray
    grasp: _Grasp | None
    contact: float


def check_motion(doc: dict[str, Any], task_path: str | Path, item: str) -> MotionReport:
    """Check every frame of the executed motion of a plan of picking up ``item``."""
    report = MotionReport()
    ex = doc.get("execution")
    if not isinstance(ex, dict) or not ex.get("frames"):
        report.problems.append("the plan has no executed motion")
        return report
    if ex.get("status") != "complete":
        report.problems.append(f"the execution stopped: {ex.get('reason')}")
    frames, fps, chart = ex["frames"], float(ex.get("fps") or 30), ex.get("chart") or []
    report.frames = len(frames)
    solids, body = read_solids(task_path), figure(agent_entry(task_path))
    poses = [pose_of(body, f["posture"]) for f in frames]
    report.problems += timing(frames, fps, ex.get("duration"))
    report.problems += order(doc.get("motions") or [], chart)
    grasp = grasp_of(chart, item)
    if grasp is None:
        report.problems.append(f"the executed chart has no grasp of the {item}")
    item_solids = [s for s in solids if s.obj == item]
    contact = -np.inf
    if grasp is not None:
        contact = _palm_depth(poses[nearest(frames, grasp.start)], grasp.hand, item_solids)
    scene = _Scene(
        solids,
        item,
        item_solids,
        supports(item_solids, solids),
        np.mean([b for s in item_solids for b in s.bounds] or [np.zeros(3)], axis=0),
        grasp,
        contact,
    )
    for k, (frame, pose) in enumerate(zip(frames, poses, strict=True)):
        report.problems += consistency(pose, frame, f"t = {frame['time']:.2f} s")
        problems, least = contacts(scene, frame, pose, k in _hand_frames(frames, grasp))
        report.problems += problems
        report.least_clearance = min(report.least_clearance, least)
    problems, report.worst_slide = foot_slides(frames, poses)
    report.problems += problems
    problems, report.least_margin = balance(frames, poses)
    report.problems += problems
    problems, report.fastest = speeds(frames, poses, fps)
    report.problems += problems
    return report


def _hand_frames(frames: list[dict[str, Any]], grasp: _Grasp | None) -> set[int]:
    """The frames the hand is judged at its object: the reach's end and the last, when the
    motion got that far.
    """
    if grasp is None or grasp.target is None or frames[-1]["time"] < grasp.reach_end - EPS:
        return set()
    return {nearest(frames, grasp.reach_end), len(frames) - 1}


def contacts(
    scene: _Scene, frame: dict[str, Any], pose: Any, at_object: bool
) -> tuple[list[str], float]:
    """One frame's collisions, the hand at its object (when ``at_object``), and the least
    clearance [m]. From the start of the reach on, the grasping hand has the allowances of
    :func:`plan_checks.collisions`; before the grasp its palm reaches no deeper into the
    item than at the grasp instant; from the grasp on the item is where ``"held"`` carries it.
    """
    where, grasp, item = f"t = {frame['time']:.2f} s", scene.grasp, scene.item
    out: list[str] = []
    carried = scene.item_solids
    if grasp is not None and frame["time"] >= grasp.start - EPS and frame.get("held"):
        carried = moved(carried, carrier(scene.centre, frame["held"]))
    solids = [s for s in scene.solids if s.obj != item] + carried
    held: set[str] = set()
    if grasp is not None and frame["time"] >= grasp.reach_start - EPS:
        held = {grasp.hand}
        depth = _palm_depth(pose, grasp.hand, carried)
        limit = max(scene.contact, PENETRATION) + PENETRATION
        if frame["time"] < grasp.start - EPS and depth > limit:
            at = f"{scene.contact * 100:.1f} cm" if scene.contact > 0 else "clear of it"
            out.append(
                f"{where}: the {grasp.hand} {depth * 100:.1f} cm inside the {item} before "
                f"the grasp, deeper than at the grasp ({at})"
            )
    out += collisions(pose, solids, item, scene.support, held, where)
    if at_object and grasp is not None and grasp.target is not None:
        target = grasp.target
        if carried is not scene.item_solids:
            t = carrier(scene.centre, frame["held"])
            target = t[:3, :3] @ target + t[:3, 3]
        out += hand_at(pose, grasp.hand, target, carried, where)
    return out, clearance(pose, solids, item, scene.support, held)


def timing(frames: list[dict[str, Any]], fps: float, duration: Any) -> list[str]:
    """Frames one per 1/fps from 0 to the duration inclusive (the last may come sooner: the
    chart's end, when it is no whole number of frames).
    """
    times = np.array([f["time"] for f in frames], dtype=float)
    expected = np.arange(len(times)) / fps
    if len(times) > 1 and expected[-2] < times[-1] <= expected[-1] + 1e-9:
        expected[-1] = times[-1]
    out = []
    if np.max(np.abs(times - expected)) > 1e-3:
        k = int(np.argmax(np.abs(times - expected)))
        out.append(f"frame {k} is at t = {times[k]:.3f} s, not {expected[k]:.3f} s (1/fps)")
    if isinstance(duration, int | float) and abs(times[-1] - duration) > 0.5 / fps + 1e-3:
        out.append(f"the last frame is at t = {times[-1]:.2f} s, the duration {duration:.2f} s")
    return out


def consistency(pose: Any, frame: dict[str, Any], where: str) -> list[str]:
    """Every named point of the frame where its posture puts it, to :data:`CONSISTENT`."""
    worst, name = 0.0, ""
    for k, p in frame.get("points", {}).items():
        at = pose.com() if k == "com" else pose.point(k)
        worst, name = max((worst, name), (float(np.linalg.norm(np.asarray(at) - p)), k))
    if worst > CONSISTENT + 1e-9:
        return [f"{where}: its {name} is {worst * 1000:.1f} mm from where its posture puts it"]
    return []


def order(planned: list[dict[str, Any]], chart: list[dict[str, Any]]) -> list[str]:
    """The chart's entries of origin "planned", by start, name the planned motions in their
    order by start (ties in either kept as they come), each planned motion at least once, the
    same primitive.
    """
    out = []
    executed = sorted(
        (c for c in chart if c.get("origin") == "planned"), key=lambda c: c.get("start", 0.0)
    )
    seen: set[int] = set()
    last = -np.inf
    for c in executed:
        i = c.get("planned")
        if not isinstance(i, int) or not 0 <= i < len(planned):
            out.append(f"the executed {c.get('action')} names no planned motion ({i})")
            continue
        seen.add(i)
        if c.get("primitive") != planned[i].get("primitive"):
            out.append(f"the executed {c.get('action')} is not the planned {planned[i]['action']}")
        if planned[i]["start"] < last - EPS:
            out.append(f"{planned[i]['action']} runs out of the planned order")
        last = max(last, planned[i]["start"])
    out += [
        f"the planned {m['action']} was not executed"
        for i, m in enumerate(planned)
        if i not in seen
    ]
    return out


#: How close [s] one move of a hand must follow another to count as the same reach.
CHAINED = 0.05


def grasp_of(chart: list[dict[str, Any]], item: str) -> _Grasp | None:
    """The executed grasp of the item and the reach of its hand that ends at or before it."""
    for c in chart:
        g = GRASP.search(c.get("action", "")) if c.get("primitive") == "grasp" else None
        if g is None or g[2] != item:
            continue
        reaches = sorted(
            (m["end"], m["start"], t[1], m.get("origin"))
            for m in chart
            if (t := target_of(m)) and t[0] == g[1] and m["end"] <= c["start"] + EPS
        )
        if not reaches:
            return _Grasp(g[1], c["start"], c["start"], None, c["start"])
        end, begin, target, origin = reaches[-1]
        # A reach stopped and rerouted by replanning is one reach: the replanned moves run
        # on from the move they stopped.
        for m_end, m_start, _, m_origin in reversed(reaches[:-1]):
            if origin != "replanned" or m_end < begin - CHAINED:
                break
            begin, origin = min(begin, m_start), m_origin
        return _Grasp(g[1], begin, end, target, c["start"])
    return None


def nearest(frames: list[dict[str, Any]], t: float) -> int:
    return int(np.argmin([abs(f["time"] - t) for f in frames]))


def _palm_depth(pose: Any, hand: str, item: list[Solid]) -> float:
    names, a, b, r = capsules_of(pose)
    k = names.index(hand)
    return max((depth_in(a[k], b[k], float(r[k]), s, np.inf) for s in item), default=-np.inf)


def clearance(pose: Any, scene: list[Solid], item: str, support: set[str], held: set[str]) -> float:
    """The least clearance [m] of any capsule from the scene, at most :data:`NEAR`
    (negative: a depth), the fingers and the contacts left out: the grasp's (the held palm
    with the object and its support, the wrist with the object) and the feet's with the floor.
    """
    names, a, b, r = capsules_of(pose)
    wrist = {n.replace("_hand", "_forearm") for n in held}
    least = NEAR
    for k, name in enumerate(names):
        if name.endswith(FINGERS_END):
            continue
        for s in scene:
            if (
                (name in held and (s.obj == item or s.label in support))
                or (name in wrist and s.obj == item)
                or (name.endswith(SOLES) and s.obj == "floor")
            ):
                continue
            least = min(least, -depth_in(a[k], b[k], float(r[k]), s, NEAR))
    return least


def carrier(centre: np.ndarray, held: dict[str, Any]) -> np.ndarray:
    """A frame's ``"held"`` as the rigid motion (4 × 4) of the object from where the scene
    puts it, x -> R (x - c) + p: ``centre`` c its bounding box's centre there [m], ``"held"``
    that centre now (``position`` p [m]) and the rotation R since (``rotation``, a unit
    quaternion w, x, y, z).
    """
    rot = Rotation.from_quat(held["rotation"], scalar_first=True).as_matrix()
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rot, np.asarray(held["position"]) - rot @ centre
    return t


def moved(item: list[Solid], t: np.ndarray) -> list[Solid]:
    """The item's solids carried by the rigid motion ``t`` (4 × 4)."""
    rot, off = t[:3, :3], t[:3, 3]
    out = []
    for s in item:
        corners = np.array(list(product(*zip(*s.bounds, strict=True))))
        world = corners @ rot.T + off
        sdf = (lambda f: lambda p: f((p - off) @ rot))(s.sdf)
        out.append(Solid(s.obj, s.name, np.array([world.min(0), world.max(0)]), sdf))
    return out


def main(argv: list[str] | None = None) -> int:
    """``python benchmarks/motion_checks.py PLAN.json TASK.toml ITEM``: print the checks'
    figures and problems as JSON; exit 1 when there are problems.
    """
    import argparse
    import json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan", type=Path, help="a plan.json with its execution")
    parser.add_argument("task", type=Path, help="the task file it was planned from")
    parser.add_argument("item", help="the object picked up")
    args = parser.parse_args(argv)
    report = check_motion(json.loads(args.plan.read_text(encoding="utf-8")), args.task, args.item)
    print(json.dumps(report.figures() | {"problems": report.problems}, indent=2))
    return 0 if report.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
