"""Physics checks of an executed motion's feet, balance and joint speeds, frame by frame
(issue 15, "Tests"; paper §3.3: the feet on the ground, the centre of mass over them), for
:mod:`motion_checks`, written apart from the planner and the executor like it:

- **foot slide**: a standing foot's sole corners on the floor move less than :data:`SLIDE`
  horizontally from where its stance started, and a standing foot touches the floor;
- **balance**: the centre of mass's ground point inside the support polygon of the standing
  soles (both, or the stance foot's), a margin of 0 allowed;
- **joint speeds**: no parameter faster between frames than
  :func:`posplan.body.joint_speeds.peak_speeds`, nor changing in one frame by more than its
  bound over the frame rate.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from plan_checks import CONTACT, margin, sole_corners

from posplan.body.joint_speeds import peak_speeds

#: The farthest a standing foot's sole may slide over its stance [m].
SLIDE = 0.005


def standing(frame: dict[str, Any], pose: Any, side: str) -> bool:
    """Whether a foot stands in a frame: as its ``"support"`` says, else its forefoot on the
    floor (within :data:`plan_checks.CONTACT`).
    """
    if frame.get("support") in ("both", "left", "right"):
        return frame["support"] in ("both", side)
    return bool(np.max(np.abs(sole_corners(pose, side)[1][:, 2])) <= CONTACT)


def _sole(pose: Any, side: str) -> np.ndarray:
    return np.vstack(sole_corners(pose, side))


def foot_slides(frames: list[dict[str, Any]], poses: list[Any]) -> tuple[list[str], float]:
    """Problems with the standing feet, and the worst slide [m]: each standing foot's sole
    corners on the floor (within CONTACT) at a frame and at the start of its stance, how far
    apart horizontally.
    """
    out, worst = [], 0.0
    for side in ("left", "right"):
        anchor: np.ndarray | None = None
        began, slid = 0.0, (0.0, 0.0)
        for frame, pose in zip(frames, poses, strict=True):
            if not standing(frame, pose, side):
                if slid[0] > SLIDE:
                    out.append(_slid(side, began, slid))
                anchor, slid = None, (0.0, 0.0)
                continue
            corners = _sole(pose, side)
            on = np.abs(corners[:, 2]) <= CONTACT
            if not on.any():
                out.append(
                    f"t = {frame['time']:.2f} s: the {side} foot stands "
                    f"{np.min(corners[:, 2]) * 100:.1f} cm off the floor"
                )
            if anchor is None:
                anchor, began = corners, frame["time"]
            both = on & (np.abs(anchor[:, 2]) <= CONTACT)
            if both.any():
                d = float(np.max(np.linalg.norm(corners[both, :2] - anchor[both, :2], axis=1)))
                slid = max(slid, (d, frame["time"]))
                worst = max(worst, d)
        if slid[0] > SLIDE:
            out.append(_slid(side, began, slid))
    return out, worst


def _slid(side: str, began: float, slid: tuple[float, float]) -> str:
    return (
        f"the {side} foot slides {slid[0] * 1000:.1f} mm over its stance from "
        f"t = {began:.2f} s (by t = {slid[1]:.2f} s)"
    )


def balance(frames: list[dict[str, Any]], poses: list[Any]) -> tuple[list[str], float]:
    """Problems with the balance (the first three), and the least margin [m] of the centre of
    mass inside the support polygon of the standing soles' corners on the floor (−1 m where
    they make no polygon).
    """
    out, least = [], np.inf
    for frame, pose in zip(frames, poses, strict=True):
        feet = [s for s in ("left", "right") if standing(frame, pose, s)]
        corners = [_sole(pose, s) for s in feet]
        polygon = np.vstack([c[np.abs(c[:, 2]) <= CONTACT][:, :2] for c in corners] or [[]])
        m = margin(np.asarray(pose.com())[:2], polygon) if len(polygon) >= 3 else -1.0
        least = min(least, m)
        stance = " and ".join(feet) or "no"
        where = f"t = {frame['time']:.2f} s"
        if m == -1.0:  # plan_checks.margin's answer to a polygon that is a line or less
            out.append(
                f"{where}: no support polygon ({stance} foot standing: its {len(polygon)} "
                "sole corners on the floor span no area)"
            )
        elif m < -0.0005:
            out.append(
                f"{where}: the centre of mass {-m * 100:.1f} cm outside the support polygon "
                f"({stance} foot standing)"
            )
    return out[:3], float(least)


def speeds(
    frames: list[dict[str, Any]], poses: list[Any], fps: float
) -> tuple[list[str], tuple[str, float]]:
    """Problems with the joint speeds, and the fastest parameter with its speed (between
    consecutive frames, and its change in one frame times the frame rate, the larger) as a
    share of its peak.
    """
    if len(poses) < 2:
        return [], ("", 0.0)
    body = poses[0].body
    q = np.array([p.q for p in poses])
    t = np.array([f["time"] for f in frames], dtype=float)
    step = np.abs(np.diff(q, axis=0))
    rate = np.maximum(step / np.maximum(np.diff(t), 1e-9)[:, None], step * fps)
    share = rate / peak_speeds(body)
    worst = share.max(axis=0)
    out = []
    for i in np.argsort(-worst)[:3]:
        if worst[i] <= 1.0 + 1e-9:
            break
        k = int(np.argmax(share[:, i]))
        p = body.params[i]
        unit, scale = ("m/s", 1.0) if p.kind == "translation" else ("deg/s", np.degrees(1.0))
        out.append(
            f"{p.name} moves at {rate[k, i] * scale:.0f} {unit} between t = {t[k]:.2f} and "
            f"{t[k + 1]:.2f} s, {worst[i]:.1f} times its peak {rate[k, i] * scale / worst[i]:.0f}"
            f" {unit}"
        )
    i = int(np.argmax(worst))
    return out, (body.params[i].name, float(worst[i]))
