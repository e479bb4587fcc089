"""What ``posplan body`` shows of a figure: its joints and limits, degrees of freedom, segment
masses and control points (paper §2.1, Tables 1–2), as JSON and as a text table.

Limits are reported per joint degree of freedom in degrees (the root's translations in
metres). A vertebra's degree of freedom is driven by a shared torso or neck parameter with a
fixed weight (θ = w q), so its limits are w times the parameter's limits.
"""

from __future__ import annotations

from collections.abc import Iterable
from math import degrees
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from posplan.body.kinematics import Pose
    from posplan.body.model import Body
    from posplan.body.skeleton import Dof

#: The paper's control points under the names the JSON documents (docs/body.md), first.
MAIN_POINTS = (
    "pelvis",
    "head",
    "eyes",
    "left_hand",
    "right_hand",
    "left_foot",
    "right_foot",
    "left_shoulder",
    "right_shoulder",
)
#: Decimal places kept in the JSON: enough for any use, few enough to hide float noise.
_M, _DEG = 9, 6


def dof_limits(body: Body, dof: Dof) -> dict[str, list[float]]:
    """The ``maximal`` and ``comfortable`` (lo, hi) of one joint degree of freedom [deg, or m
    for a translation]: the driving parameter's limits times the degree of freedom's weight.
    """
    spec = body.params[body.param_index[dof.param]]
    convert = degrees if dof.kind == "rotation" else float

    def band(pair: tuple[float, float]) -> list[float]:
        lo, hi = sorted((dof.weight * pair[0], dof.weight * pair[1]))
        return [round(convert(lo), _DEG) + 0.0, round(convert(hi), _DEG) + 0.0]

    return {"maximal": band(spec.limits), "comfortable": band(spec.comfortable)}


def figure_json(body: Body, pose: Pose) -> dict[str, object]:
    """The figure as JSON: ``joints``, ``dof``, ``segments``, ``points`` (world positions in
    ``pose`` [m], with ``com``), ``measures`` and ``joint_count``.
    """
    joints = [
        {
            "name": j.name,
            "parent": j.parent,
            "label": j.label,
            "hand": j.hand,
            "dof": [d.name for d in j.dofs],
            "limits": {d.name: dof_limits(body, d) for d in j.dofs},
        }
        for j in body.joints
    ]
    return {
        "joints": joints,
        "dof": {
            "with_hands": body.dof_count(True),
            "without_hands": body.dof_count(False),
            "root": sum(len(j.dofs) for j in body.joints if j.parent is None),
        },
        "segments": [{"name": s.name, "mass": s.mass} for s in body.segments],
        "points": control_point_positions(body, pose),
        "measures": body.measures.to_json(),
        "joint_count": len(body.joints),
    }


def control_point_positions(body: Body, pose: Pose) -> dict[str, list[float]]:
    """Every control point's world position in ``pose`` [m], the main ones first, then the
    centre of mass as ``com``.
    """
    names = [*MAIN_POINTS, *(n for n in body.points if n not in MAIN_POINTS)]
    out = {n: _rounded(pose.point(n)) for n in names}
    out["com"] = _rounded(pose.com())
    return out


def _rounded(v: Iterable[float]) -> list[float]:
    # + 0.0 turns the -0.0 of a rounded -1e-18 into 0.0.
    return [round(float(x), _M) + 0.0 for x in v]


def figure_table(body: Body, pose: Pose) -> str:
    """The figure as aligned text: the joints with their degrees of freedom and limits, the
    totals of degrees of freedom, the segment masses and the control points.
    """
    m = body.measures
    who = f", percentile {m.percentile:g}" if m.percentile is not None else ""
    lines = [f"figure: stature {m.stature:.3f} m, mass {m.mass:.1f} kg, {m.sex}{who}", ""]
    rows = [("joint", "parent", "dof", "maximal", "comfortable")]
    for j in body.joints:
        for k, d in enumerate(j.dofs):
            lim = dof_limits(body, d)
            unit = "°" if d.kind == "rotation" else " m"
            first = k == 0
            rows.append(
                (
                    j.name if first else "",
                    (j.parent or "-") if first else "",
                    d.name,
                    _band(lim["maximal"], unit),
                    _band(lim["comfortable"], unit),
                )
            )
    lines += _columns(rows, right=(3, 4))
    lines += [
        "",
        f"joints: {len(body.joints)} ({body.body_joints} without the fingers)",
        f"degrees of freedom: {body.dof_count(True)} with the hands, "
        f"{body.dof_count(False)} without, plus 6 of the root",
        "",
    ]
    seg_rows = [("segment", "mass [kg]")]
    seg_rows += [(s.name, f"{s.mass:.3f}") for s in body.segments]
    seg_rows.append(("total", f"{body.total_mass:.3f}"))
    lines += _columns(seg_rows, right=(1,))
    lines.append("")
    point_rows = [("control point", "x [m]", "y [m]", "z [m]")]
    for name, (x, y, z) in control_point_positions(body, pose).items():
        point_rows.append((name, f"{x:.3f}", f"{y:.3f}", f"{z:.3f}"))
    lines += _columns(point_rows, right=(1, 2, 3))
    return "\n".join(lines)


def _band(pair: list[float], unit: str) -> str:
    return f"{pair[0]:.1f} to {pair[1]:.1f}{unit}"


def _columns(rows: list[tuple[str, ...]], right: tuple[int, ...] = ()) -> list[str]:
    """Rows as lines of aligned columns, a rule under the header; columns in ``right`` are
    right-aligned.
    """
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]

    def line(r: tuple[str, ...]) -> str:
        cells = [
            cell.rjust(w) if c in right else cell.ljust(w)
            for c, (cell, w) in enumerate(zip(r, widths))
        ]
        return "  ".join(cells).rstrip()

    return [line(rows[0]), "  ".join("-" * w for w in widths), *(line(r) for r in rows[1:])]


__all__ = ["MAIN_POINTS", "control_point_positions", "dof_limits", "figure_json", "figure_table"]
