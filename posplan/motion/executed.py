"""The executed motion as data: its frames, its replanning cycles and the chart as executed
(paper §3.1, the execution process; DESIGN.md §10, ``plan.json``'s ``execution``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from posplan.body import Body, Pose
from posplan.motion.schedule import Motion

#: The control points each frame reports (DESIGN.md §10), by the figure's point names: the
#: parts the rules move and the pivots they move them about (Tables 1-2), the heels and toes
#: (the support polygon's ends, §3.3); and the centre of mass, ``com``.
FRAME_POINTS = (
    "pelvis",
    "head",
    "eyes",
    "waist",
    "left_shoulder",
    "right_shoulder",
    "left_hand",
    "right_hand",
    "left_foot",
    "right_foot",
    "left_heel",
    "left_toes",
    "right_heel",
    "right_toes",
)
#: Decimals of lengths [m] a frame reports (0.1 mm), and of its posture parameters
#: ([rad] and [m]: a micro-radian, so that files written from them reproduce the motion).
LENGTH_DECIMALS, POSTURE_DECIMALS = 4, 6


@dataclass(frozen=True)
class Held:
    """An object carried by a hand: its name, the hand, and its pose as a rigid motion from
    where the scene puts it (``position`` of its centre [m], ``rotation`` a unit quaternion
    w, x, y, z).
    """

    obj: str
    hand: str
    position: tuple[float, float, float]
    rotation: tuple[float, float, float, float]

    def to_json(self) -> dict[str, Any]:
        return {
            "object": self.obj,
            "hand": self.hand,
            "position": _rounded(self.position, LENGTH_DECIMALS),
            "rotation": _rounded(self.rotation, POSTURE_DECIMALS),
        }


@dataclass(frozen=True)
class Frame:
    """One frame: ``time`` [s], the posture ``q``, the feet that stand (``support``), the
    centre of mass's balance margin and the least capsule clearance [m], the held object, and
    the executed chart's motions running then.
    """

    time: float
    q: np.ndarray
    support: str
    margin: float | None
    clearance: float
    held: Held | None = None
    motions: tuple[int, ...] = ()

    def to_json(self, body: Body) -> dict[str, Any]:
        pose = Pose(body, self.q)
        points = {name: _rounded(pose.point(name), LENGTH_DECIMALS) for name in FRAME_POINTS}
        points["com"] = _rounded(pose.com(), LENGTH_DECIMALS)
        clearance = None if not np.isfinite(self.clearance) else self.clearance
        return {
            "time": round(self.time, 6) + 0.0,
            "posture": {
                p.name: round(float(v), POSTURE_DECIMALS) + 0.0 for p, v in zip(body.params, self.q)
            },
            "points": points,
            "support": self.support,
            "balance": None if self.margin is None else round(self.margin, LENGTH_DECIMALS) + 0.0,
            "clearance": None if clearance is None else round(clearance, LENGTH_DECIMALS) + 0.0,
            "held": None if self.held is None else self.held.to_json(),
            "motions": list(self.motions),
        }


@dataclass(frozen=True)
class Cycle:
    """A replanning cycle: when [s], why (a sentence), the part in danger, the kind
    (``avoid``: a collision-avoiding goal first, the primary goal disabled until it is met;
    ``joint-space``: a path searched in joint space), the motions it put in, the time it took
    [s], and whether it found a way.
    """

    time: float
    reason: str
    part: str
    kind: str
    replanned: tuple[str, ...]
    seconds: float
    ok: bool

    def to_json(self) -> dict[str, Any]:
        return {
            "time": round(self.time, 4) + 0.0,
            "reason": self.reason,
            "part": self.part,
            "kind": self.kind,
            "replanned": list(self.replanned),
            "seconds": round(self.seconds, 4),
            "ok": self.ok,
        }


@dataclass
class Execution:
    """What executing a chart gave: ``status`` (``complete``, or ``stopped`` with the
    ``reason``), the frame rate [1/s], the frames, the replanning cycles, the chart as
    executed, the compute time [s], and each frame solve's positioner time [s] and count of
    potential evaluations (a measure of the work that a loaded machine does not change).
    """

    body: Body
    fps: float
    frames: list[Frame]
    chart: list[Motion]
    cycles: list[Cycle] = field(default_factory=list)
    status: str = "complete"
    reason: str | None = None
    compute_seconds: float = 0.0
    solve_seconds: list[float] = field(default_factory=list)
    solve_evaluations: list[int] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "complete"

    @property
    def duration(self) -> float:
        return self.frames[-1].time if self.frames else 0.0

    def frame_at(self, t: float) -> Frame:
        """The frame nearest to time ``t`` [s] (an execution always has its first frame)."""
        if not self.frames:
            raise ValueError("an execution with no frames has no frame at any time")
        return min(self.frames, key=lambda f: abs(f.time - t))

    def to_json(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "reason": self.reason,
            "fps": self.fps,
            "duration": round(self.duration, 6) + 0.0,
            "compute_seconds": round(self.compute_seconds, 3),
            "frames": [f.to_json(self.body) for f in self.frames],
            "cycles": [c.to_json() for c in self.cycles],
            "chart": [m.to_json() for m in self.chart],
        }


def _rounded(values: Sequence[float] | np.ndarray, decimals: int) -> list[float]:
    return [round(float(v), decimals) + 0.0 for v in values]
