"""A picture of a task: a top view and a side view of the scene's parts and of the agent's
standing figure (DESIGN.md §9; paper §1, figure 1: the agent in front of the table).

Each part is drawn as its orthographic shadow: a convex piece (a box, a cylinder, a sphere,
or a convex piece of a mesh) as the convex hull of its projected vertices, any other piece of
a mesh as the union of its projected triangles. The figure is drawn as the 2-D stadiums of
its collision capsules (:mod:`posplan.body.picture`), so the outline is the geometry the
planner checks. The top view looks down −z (x right, y up); the side view looks along +y
from the agent's right when it faces +x (x right, z up). Far things are drawn first. The
picture is rendered off-screen with matplotlib's Agg canvas and written atomically.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from posplan.body.geometry import world_capsules
from posplan.body.picture import stadium
from posplan.errors import UsageError
from posplan.world.validation import FOOTPRINT_RADIUS

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from posplan.body.kinematics import Pose
    from posplan.world.scene import Part
    from posplan.world.task import Task

#: Colours of the objects, in file order (matplotlib's tab10, without its grey).
_COLOURS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
    "#17becf",
)
_FIGURE = "#5a6b7b"
#: The views: (title, world axes across and up, the depth axis, whether a small depth value
#: is far from the viewer).
_VIEWS = (
    ("top", (0, 1), 2, True),
    ("side (looking along +y)", (0, 2), 1, False),
)


def draw_scene(task: Task, pose: Pose, path: str | os.PathLike[str], dpi: int = 150) -> Path:
    """Write a PNG of ``task``'s scene with the figure in ``pose`` to ``path`` [a file; its
    folder must exist]. Returns the path written; a failure leaves no file behind and raises
    :class:`~posplan.errors.UsageError`.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    target = Path(path)
    fig = Figure(figsize=(12.0, 6.0), dpi=dpi)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    colours = {o.name: _COLOURS[i % len(_COLOURS)] for i, o in enumerate(task.scene.objects)}
    for ax, (title, plane, depth, far_is_low) in zip(axes, _VIEWS):
        _draw_parts(ax, task, plane, depth, far_is_low, colours)
        _draw_figure(ax, pose, plane, depth, far_is_low)
        ax.set_title(title)
        ax.set_aspect("equal")
        ax.grid(True, linewidth=0.3, alpha=0.5)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]" if plane[1] == 1 else "z [m]")
    top, side = axes
    _agent_marks(top, task)
    side.axhline(0.0, color="black", linewidth=0.8)
    for o in task.scene.objects:  # above each object's shadow, clear of the others' names
        (x0, _, _), (x1, y1, _) = o.bounds
        top.annotate(
            o.name,
            (0.5 * (x0 + x1), y1),
            xytext=(0, 2),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize=8,
            zorder=20,
        )
    top.margins(0.08)  # room for the names above the shadows
    top.autoscale_view()
    handles = [
        _patch(colours[o.name], o.name + (" (movable)" if o.movable else ""))
        for o in task.scene.objects
    ]
    handles.append(_patch(_FIGURE, f"{task.agent.name} ({task.agent.stature:.2f} m)"))
    side.legend(handles=handles, loc="upper right", fontsize=8)
    fig.suptitle(f"{task.path.name}: {task.goal}")
    fig.tight_layout()
    _save(fig, target)
    return target


def _draw_parts(
    ax: Axes,
    task: Task,
    plane: tuple[int, int],
    depth: int,
    far_is_low: bool,
    colours: dict[str, str],
) -> None:
    from matplotlib.collections import PolyCollection

    def nearness(part: Part) -> float:
        b = part.bounds
        return b[1, depth] if far_is_low else -b[0, depth]

    drawn = [(part, part_outlines(part, plane)) for part in sorted(task.scene.parts, key=nearness)]
    # One collection per part, not one patch per polygon: a mesh part of thousands of
    # triangles then draws in milliseconds rather than seconds.
    for part, outlines in drawn:
        fill = PolyCollection(
            [outline for outline, _ in outlines],
            closed=True,
            facecolors=colours[part.object],
            alpha=0.55,
            edgecolors="none",
        )
        ax.add_collection(fill, autolim=True)
    # The outlines again, over every fill: a part hidden by a nearer one (the block under
    # the table top, seen from above) still shows where it is.
    for part, outlines in drawn:
        edges = [outline for outline, edged in outlines if edged]
        if edges:
            ax.add_collection(
                PolyCollection(
                    edges,
                    closed=True,
                    facecolors="none",
                    linewidths=0.8,
                    edgecolors=colours[part.object],
                    zorder=5,
                ),
                autolim=True,
            )
    ax.autoscale_view()


def part_outlines(part: Part, plane: tuple[int, int]) -> list[tuple[np.ndarray, bool]]:
    """The shadow of ``part`` on the plane of world axes ``plane`` [m], as polygons (k × 2)
    each with whether it is an outline (a convex piece's hull) or a triangle of a
    non-convex piece.
    """
    from scipy.spatial import ConvexHull, QhullError

    mesh = part.world_mesh
    pieces = [mesh] if part.kind != "mesh" else mesh.split(only_watertight=False)
    out: list[tuple[np.ndarray, bool]] = []
    for piece in pieces:
        flat = np.asarray(piece.vertices)[:, plane]
        if part.kind != "mesh" or (piece.is_watertight and piece.is_convex):
            try:
                hull = ConvexHull(flat)
                out.append((flat[hull.vertices], True))
                continue
            except QhullError:  # a flat piece seen edge-on: its triangles are lines
                pass
        out.extend((t, False) for t in np.asarray(piece.triangles)[:, :, plane])
    return out


def _draw_figure(
    ax: Axes, pose: Pose, plane: tuple[int, int], depth: int, far_is_low: bool
) -> None:
    from matplotlib.patches import Polygon

    a, b, r = world_capsules(pose)
    nearness = 0.5 * (a[:, depth] + b[:, depth]) * (1.0 if far_is_low else -1.0)
    for k in np.argsort(nearness):
        outline = stadium(a[k, list(plane)], b[k, list(plane)], float(r[k]))
        ax.add_patch(
            Polygon(
                outline,
                closed=True,
                facecolor=_FIGURE,
                edgecolor="white",
                linewidth=0.3,
                alpha=0.9,
                zorder=10,
            )
        )
    ax.autoscale_view()


def _agent_marks(ax: Axes, task: Task) -> None:
    """The footprint that the task file's checks keep clear, and the facing direction."""
    from matplotlib.patches import Circle

    x, y = task.agent.position
    ax.add_patch(
        Circle(
            (x, y),
            FOOTPRINT_RADIUS,
            fill=False,
            linestyle="--",
            linewidth=0.8,
            edgecolor=_FIGURE,
            zorder=11,
        )
    )
    length = 0.4
    dx, dy = length * np.cos(task.agent.facing_rad), length * np.sin(task.agent.facing_rad)
    ax.annotate(
        "",
        (x + dx, y + dy),
        (x, y),
        zorder=12,
        arrowprops={"arrowstyle": "->", "color": "black", "linewidth": 1.0},
    )
    ax.update_datalim(
        [
            [x - FOOTPRINT_RADIUS, y - FOOTPRINT_RADIUS],
            [x + dx, y + dy],
            [x + FOOTPRINT_RADIUS, y + FOOTPRINT_RADIUS],
        ]
    )
    ax.autoscale_view()


def _patch(colour: str, label: str) -> object:
    from matplotlib.patches import Patch

    return Patch(facecolor=colour, alpha=0.7, label=label)


def _save(fig: object, target: Path) -> None:
    """Write through a temporary file beside ``target``, then rename it into place."""
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise UsageError(f"{target}: cannot be written: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format="png")  # type: ignore[attr-defined]
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes the file private; a new file is not
        os.replace(tmp, target)
    except OSError as exc:
        raise UsageError(f"{target}: cannot be written: {exc.strerror}") from None
    finally:
        Path(tmp).unlink(missing_ok=True)
