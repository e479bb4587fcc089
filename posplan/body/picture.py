"""A picture of the figure: front and side views of its capsules (paper §2.1, Figure 1).

:func:`draw_figure` projects each capsule of :mod:`posplan.body.geometry` orthographically;
the projection of a capsule is exactly a 2-D stadium (the projected segment swept by a disc of
the same radius), so the outlines are true to the collision geometry. The front view looks at
the figure from in front (from +x, the figure's left on the picture's right), the side view
from the figure's right (from −y, the figure facing right). Far capsules are drawn first.
The picture is rendered off-screen with matplotlib's Agg canvas and written atomically.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from posplan.body.geometry import world_capsules
from posplan.errors import UsageError

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from posplan.body.kinematics import Pose

#: Points per half circle of a stadium outline (odd, so that the tips are on it).
_ARC = 17
#: Control points that crowd the front view (they lie on the sole or on the hand's line).
_FRONT_SKIP = ("heel", "ball", "toes", "fingertip", "wrist")
#: Labels lifted [points] off a neighbour at the same height.
_LIFT = {"eyes": 5, "head": -5}


def stadium(p: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    """The outline of the 2-D stadium around segment ``p``–``q`` of radius ``r`` [m], as a
    closed polygon (k × 2); a circle when the points coincide.
    """
    d = q - p
    length = float(np.hypot(d[0], d[1]))
    theta = float(np.arctan2(d[1], d[0])) if length > 1e-12 else 0.0
    around_q = theta + np.linspace(-np.pi / 2, np.pi / 2, _ARC)
    around_p = theta + np.linspace(np.pi / 2, 3 * np.pi / 2, _ARC)
    return np.vstack(
        [
            q + r * np.column_stack([np.cos(around_q), np.sin(around_q)]),
            p + r * np.column_stack([np.cos(around_p), np.sin(around_p)]),
        ]
    )


def draw_figure(pose: Pose, path: str | os.PathLike[str], dpi: int = 150) -> Path:
    """Write a PNG of ``pose`` to ``path``: a front view (y–z) and a side view (x–z), in
    metres, with the capsules, the joints as dots, the control points labelled and the ground
    line. Returns the path written. Raises :class:`~posplan.errors.UsageError` when the file
    cannot be written; a failure leaves no file behind.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    target = check_target(path)
    folder = target.parent

    fig = Figure(figsize=(9.0, 6.5), dpi=dpi)
    FigureCanvasAgg(fig)
    front, side = fig.subplots(1, 2)
    _view(front, pose, (1, 2), depth_axis=0, far_is_low=True, side_labels=True)
    front.set_title("front")
    front.set_xlabel("y [m] (figure's left →)")
    _view(side, pose, (0, 2), depth_axis=1, far_is_low=False, side_labels=False)
    side.set_title("side (from the figure's right)")
    side.set_xlabel("x [m] (forward →)")
    front.set_ylabel("z [m]")
    m = pose.body.measures
    fig.suptitle(
        f"posplan figure: {m.stature:.3f} m, {m.mass:.1f} kg, {m.sex}"
        + (f", P{m.percentile:g}" if m.percentile is not None else "")
    )
    fig.tight_layout()

    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format="png")
        os.chmod(tmp, _new_file_mode())
        os.replace(tmp, target)
    except OSError as exc:
        raise UsageError(f"{target}: cannot be written: {exc.strerror}") from None
    finally:
        Path(tmp).unlink(missing_ok=True)
    return target


def check_target(path: str | os.PathLike[str]) -> Path:
    """``path`` as a :class:`Path` if a picture can be written there; else a
    :class:`~posplan.errors.UsageError` saying why (a folder, or a missing folder).
    """
    target = Path(path)
    if target.is_dir():
        raise UsageError(f"{target}: is a folder; name a file to write")
    if not target.parent.is_dir():
        raise UsageError(f"{target}: the folder {target.parent} does not exist")
    return target


def _view(
    ax: Axes,
    pose: Pose,
    axes: tuple[int, int],
    depth_axis: int,
    far_is_low: bool,
    side_labels: bool,
) -> None:
    """One orthographic view: world axes ``axes`` across and up, ``depth_axis`` towards or
    away from the viewer (``far_is_low``: smaller values are farther away).
    """
    from matplotlib.patches import Polygon

    a, b, r = world_capsules(pose)
    i, k = axes
    for group in _groups(pose, a, b, depth_axis, far_is_low):
        outlines = [stadium(a[n, [i, k]], b[n, [i, k]], float(r[n])) for n in group]
        # Edges first, then the fills over them: a group shows the outline of its union.
        for outline in outlines:
            ax.add_patch(
                Polygon(outline, closed=True, facecolor="none", edgecolor="#35506b", linewidth=1.6)
            )
        for outline in outlines:
            ax.add_patch(Polygon(outline, closed=True, facecolor="#c9d6e3", edgecolor="none"))
    joints = pose.positions[: pose.body.body_joints]
    ax.plot(joints[:, i], joints[:, k], "o", color="#b03a2e", markersize=2.2, zorder=3)

    for name in pose.body.points:
        side = name.split("_", 1)[0] if name.startswith(("left_", "right_")) else None
        base = name.split("_", 1)[1] if side else name
        if side_labels and (side is None or base in _FRONT_SKIP):
            continue
        if not side_labels and (side == "right" or base == "hip"):
            continue  # the right side and the hips hide behind the left side and the pelvis
        x = pose.point(name)
        ax.plot(x[i], x[k], ".", color="#555555", markersize=2.5, zorder=4)
        label = name if side_labels else base
        style = {"fontsize": 5.5, "color": "#666666", "zorder": 5, "textcoords": "offset points"}
        if abs(x[k]) < 1e-6:  # on the sole: written downwards, below the ground line
            ax.annotate(
                label, (x[i], x[k]), xytext=(0, -3), ha="center", va="top", rotation=90, **style
            )
            continue
        right = side != "right"
        ax.annotate(
            label,
            (x[i], x[k]),
            xytext=(4 if right else -4, _LIFT.get(base, 0)),
            ha="left" if right else "right",
            va="center",
            **style,
        )
    com = pose.com()
    ax.plot(com[i], com[k], "x", color="#1e7d32", markersize=5, zorder=4)
    ax.annotate(
        "com",
        (com[i], com[k]),
        xytext=(-4, 0),
        textcoords="offset points",
        fontsize=5.5,
        color="#1e7d32",
        ha="right",
        va="center",
    )

    lo = np.minimum(a, b) - r[:, None]
    hi = np.maximum(a, b) + r[:, None]
    pad = 0.1 * pose.body.measures.stature
    ax.set_xlim(lo[:, i].min() - pad, hi[:, i].max() + pad)
    ax.set_ylim(min(0.0, lo[:, k].min()) - 0.12, hi[:, k].max() + 0.05)
    ax.axhline(0.0, color="#6d4c41", linewidth=1.2, zorder=0)
    ax.set_aspect("equal")
    ax.grid(True, linewidth=0.3, alpha=0.5)


def _groups(
    pose: Pose, a: np.ndarray, b: np.ndarray, depth_axis: int, far_is_low: bool
) -> list[list[int]]:
    """Capsule indices in drawing order, far first: the trunk's capsules as one group (it
    reads as one body), every other capsule alone.
    """
    from posplan.body.geometry import capsules

    names = [c.name for c in capsules(pose.body)][: len(a)]
    trunk = [n for n, name in enumerate(names) if name.startswith("trunk_")]
    groups = [trunk] + [[n] for n, name in enumerate(names) if not name.startswith("trunk_")]
    depth = np.maximum(a[:, depth_axis], b[:, depth_axis])
    key = [float(np.mean(depth[g])) for g in groups]
    order = np.argsort(key if far_is_low else [-x for x in key], kind="stable")
    return [groups[n] for n in order]


def _new_file_mode() -> int:
    """The mode a newly created file gets under the current umask (mkstemp's is private)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


__all__ = ["check_target", "draw_figure", "stadium"]
