"""The chart of a plan drawn as a picture (paper §3.1: the plan's primitive motions, each
with a start and an end time, and §2.1, Tables 1-2: each primitive moves one body part).

Each primitive motion is a horizontal bar from its start to its end [s] on a time axis; the
bars are grouped in lanes, one lane per body part, and motions of one part that overlap in
time are stacked in sub-rows of its lane so the overlap shows. :func:`lay_out` computes the
bars; :func:`draw_chart` writes the PNG and the SVG, each atomically. A plan with no motions
(a goal that holds already) gets an empty chart that says so. The files are reproducible:
identical charts give byte-identical files (no date in the SVG, its ids from a fixed salt).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from posplan.body.picture import check_target
from posplan.compiler.program import Program
from posplan.compiler.terms import PART, Struct, Term, Var
from posplan.compiler.writer import pretty
from posplan.errors import PosplanError, UsageError
from posplan.planner.records import ChartEntry

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# The lane of a motion whose primitive declares no part: it moves the whole figure.
WHOLE_BODY = "whole body"

# Which argument of the prelude's primitives (posplan/stdlib_rules/prelude.rules) is the
# part it moves, by name/arity; an atom instead of an index is the part itself.
_PRELUDE_PARTS: dict[str, int | str] = {
    "move/4": 2,
    "orient/4": 2,
    "step/3": 1,
    "walk/2": "pelvis",
    "grasp/3": 1,
    "lift/3": 1,
    "release/3": 1,
}

# Longest label drawn on a bar (characters); longer ones end in "...".
LABEL_CHARS = 60

#: What the chart of a plan with no motions says.
NO_MOTION = "no motion is needed: the goal holds already"

#: Saving options that keep the files the same from run to run: matplotlib otherwise
#: writes the date into the SVG and salts its clip-path ids at random.
_REPRODUCIBLE_RC = {"svg.fonttype": "none", "svg.hashsalt": "posplan-chart"}
_METADATA = {"svg": {"Date": None}, "png": {}}


#: Decimals of the numbers in a label (positions to the centimetre).
LABEL_DECIMALS = 2


def rounded(term: Term, decimals: int = 3) -> Term:
    """``term`` with its floats rounded to ``decimals`` (3: the millimetre for lengths [m])
    and negative zero made zero: for text a person reads, never for computing.
    """
    if isinstance(term, float):
        return round(term, decimals) + 0.0
    if isinstance(term, Struct):
        return Struct(term.name, tuple(rounded(a, decimals) for a in term.args))
    return term


def _rounded(term: Term) -> Term:
    """``term`` with its floats rounded to :data:`LABEL_DECIMALS` (for labels only)."""
    return rounded(term, LABEL_DECIMALS)


def _short(action: Term) -> str:
    """What a bar shows: ``move toes eyes [0.08, 0, 1.04]`` for ``move(agent, agent.toes,
    agent.eyes, [...])``: the agent (the first argument) left out, and from parts.
    """
    if not isinstance(action, Struct) or not action.args:
        return pretty(action)
    who = action.args[0]
    out = []
    for a in action.args[1:]:
        if isinstance(a, Struct) and a.name == PART and a.args[0] == who:
            out.append(str(a.args[1]))
        else:
            text = pretty(a)
            out.append(text.replace(f"{pretty(who)}.", "") if isinstance(who, str) else text)
    return " ".join([action.name, *out])


class ChartError(PosplanError):
    """A chart cannot be drawn (an entry with impossible times)."""


@dataclass(frozen=True)
class Bar:
    """One motion as drawn: its lane (body part), its sub-row in the lane (0 first), its
    start and end [s], its label (the action as written) and the shorter ``text`` drawn on
    the bar (the primitive and its arguments after the agent, parts without the agent).
    """

    lane: str
    row: int
    start: float
    end: float
    label: str
    text: str = ""


def part_name(term: Term) -> str:
    """The lane name of a part term: the part of a path (``ag.right_hand`` → ``right_hand``),
    else the term as written.
    """
    while isinstance(term, Struct) and term.name == PART and len(term.args) == 2:
        term = term.args[1]
    return pretty(term)


def default_part_of(action: Term) -> str:
    """The part the prelude's primitive ``action`` moves: ``move(Ag, Pivot, Part, Goal)`` →
    Part, ``orient(Ag, Pivot, Vector, Goal)`` → Vector, ``step(Ag, Foot, Goal)`` → Foot,
    ``walk`` → pelvis, ``grasp``/``lift``/``release(Ag, Hand, Obj)`` → Hand; any other
    action moves the :data:`WHOLE_BODY`.
    """
    key = action.indicator if isinstance(action, Struct) else f"{action}/0"
    where = _PRELUDE_PARTS.get(key)
    if isinstance(where, int) and isinstance(action, Struct):
        return part_name(action.args[where])
    if isinstance(where, str):
        return where
    return WHOLE_BODY


def part_of_program(program: Program) -> Callable[[Term], str]:
    """A ``part_of`` that reads each primitive's declared ``part = ...`` property in
    ``program`` (a parameter of the primitive, or a part named outright); actions whose
    primitive declares no part fall back to :func:`default_part_of`.
    """

    def part_of(action: Term) -> str:
        key = action.indicator if isinstance(action, Struct) else f"{action}/0"
        prim = program.primitives.get(key)
        if prim is None:
            return default_part_of(action)
        declared = dict(prim.properties).get("part")
        if declared is None:
            return default_part_of(action)
        if isinstance(declared, Var) and isinstance(prim.pattern, Struct):
            # The declared part is a parameter: take the action's argument in its place.
            for i, arg in enumerate(prim.pattern.args):
                if arg == declared and isinstance(action, Struct) and i < len(action.args):
                    return part_name(action.args[i])
            return default_part_of(action)
        return part_name(declared)

    return part_of


def lay_out(
    chart: Sequence[ChartEntry], part_of: Callable[[Term], str] = default_part_of
) -> list[Bar]:
    """The bars of ``chart``: one per entry, in the lane ``part_of(entry.action)``, in the
    lowest sub-row of that lane whose motions all end before (or when) this one starts,
    so that overlapping motions of one part never share a row. Lanes keep the order in
    which their first motion starts; bars come lane by lane, each lane by start time. An
    empty chart has no bars.
    """
    for i, e in enumerate(chart):
        if not e.end >= e.start:
            raise ChartError(
                f"chart entry {i + 1} ({pretty(e.action)}): end {e.end} s is before "
                f"start {e.start} s"
            )
    order = sorted(range(len(chart)), key=lambda i: (chart[i].start, chart[i].end, i))
    lanes: dict[str, list[float]] = {}  # lane -> end time [s] of the last bar in each row
    placed: dict[str, list[Bar]] = {}
    for i in order:
        e = chart[i]
        lane = part_of(e.action)
        ends = lanes.setdefault(lane, [])
        row = next((r for r, end in enumerate(ends) if end <= e.start), len(ends))
        if row == len(ends):
            ends.append(e.end)
        else:
            ends[row] = e.end
        label = pretty(_rounded(e.action), max_chars=LABEL_CHARS)
        bar = Bar(lane, row, e.start, e.end, label, _short(_rounded(e.action)))
        placed.setdefault(lane, []).append(bar)
    return [bar for bars in placed.values() for bar in bars]


def draw_chart(
    chart: Sequence[ChartEntry],
    path_png: str | os.PathLike[str],
    path_svg: str | os.PathLike[str],
    title: str = "",
    part_of: Callable[[Term], str] = default_part_of,
    dpi: int = 120,
) -> tuple[Path, Path]:
    """Draw ``chart`` (see :func:`lay_out`) to ``path_png`` and ``path_svg``; returns both
    paths. The time axis is in seconds [s]. In the SVG each bar is a group with id
    ``bar-N`` (N counts bars from 0) and text stays text. Both files are written to a temp
    file in their own folder and then renamed, so an error leaves neither behind.
    """
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    bars = lay_out(chart, part_of)
    try:
        png, svg = check_target(path_png), check_target(path_svg)
    except OSError as exc:  # e.g. a name too long to look up
        raise UsageError(f"{exc.filename}: cannot be written: {exc.strerror}") from None
    if not bars:
        fig = _empty_figure(title, dpi)
        _write_atomically(fig, [(png, "png"), (svg, "svg")], rc_context)
        return png, svg
    lanes = list(dict.fromkeys(b.lane for b in bars))
    rows = {lane: 1 + max(b.row for b in bars if b.lane == lane) for lane in lanes}
    # Lanes run top to bottom; each sub-row is one unit high.
    base: dict[str, float] = {}
    y = 0.0
    for lane in reversed(lanes):
        base[lane] = y
        y += rows[lane] + 0.5
    t0 = min(b.start for b in bars)
    t1 = max(b.end for b in bars)
    span = max(t1 - t0, 1e-3)

    fig = Figure(figsize=(10.0, 1.2 + 0.45 * y), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    colours = {lane: f"C{k % 10}" for k, lane in enumerate(lanes)}
    for n, b in enumerate(bars):
        # Row 0 at the top of its lane, later rows below it.
        yb = base[b.lane] + rows[b.lane] - 1 - b.row + 0.1
        width = max(b.end - b.start, span * 2e-3)  # instantaneous motions stay visible
        (rect,) = ax.barh(
            yb,
            width,
            height=0.8,
            left=b.start,
            align="edge",
            color=colours[b.lane],
            alpha=0.75,
            edgecolor="black",
        )
        rect.set_gid(f"bar-{n}")
        text = ax.text(
            b.start + span * 0.005,
            yb + 0.4,
            b.text or b.label,
            va="center",
            ha="left",
            fontsize=8,
            clip_on=True,
        )
        text.set_clip_path(rect)  # a label stays inside its bar, not over the next one
    ax.set_yticks([base[lane] + rows[lane] / 2 for lane in lanes], labels=lanes)
    for lane in lanes[1:]:
        ax.axhline(base[lane] + rows[lane] + 0.25, color="grey", linewidth=0.5)
    ax.set_ylim(-0.25, y - 0.25)
    ax.set_xlim(t0 - span * 0.02, t1 + span * 0.05)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("body part")
    ax.grid(axis="x", linestyle=":", linewidth=0.5)
    if title:
        ax.set_title(title)
    fig.tight_layout()

    _write_atomically(fig, [(png, "png"), (svg, "svg")], rc_context)
    return png, svg


def _empty_figure(title: str, dpi: int) -> Figure:
    """The chart of a plan with no motions: an empty time axis that says so."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 2.0), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.text(0.5, 0.5, NO_MOTION, transform=ax.transAxes, ha="center", va="center", gid="no-motion")
    ax.set_yticks([])
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("time [s]")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def _write_atomically(
    fig: Figure, outputs: Iterable[tuple[Path, str]], rc_context: Callable[..., Any]
) -> None:
    """Save ``fig`` in each format to a temp file beside its target, then rename them all;
    on any error no temp file remains and no target is replaced.
    """
    temps: list[tuple[str, Path]] = []
    target = Path("chart")
    try:
        for target, fmt in outputs:
            fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
            temps.append((tmp, target))
            # svg.fonttype none keeps labels as <text>, searchable and selectable.
            with os.fdopen(fd, "wb") as f, rc_context(_REPRODUCIBLE_RC):
                fig.savefig(f, format=fmt, metadata=_METADATA[fmt])
            os.chmod(tmp, _new_file_mode())
        for tmp, target in temps:
            os.replace(tmp, target)
    except OSError as exc:
        raise UsageError(f"{target}: cannot be written: {exc.strerror}") from None
    finally:
        for tmp, _ in temps:
            Path(tmp).unlink(missing_ok=True)


def _new_file_mode() -> int:
    """The mode a newly created file gets under the current umask (mkstemp's is private)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


__all__ = [
    "Bar",
    "ChartError",
    "NO_MOTION",
    "WHOLE_BODY",
    "default_part_of",
    "draw_chart",
    "lay_out",
    "part_name",
    "part_of_program",
    "rounded",
]
