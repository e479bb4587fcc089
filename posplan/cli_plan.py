"""``posplan plan``, ``posplan demo`` and ``posplan explain`` (DESIGN.md §10; paper §3.1–3.2).

``posplan plan TASK.toml --out DIR`` plans the task's goal and writes, all at once, into
``DIR``: ``plan.json`` (schema ``posplan.plan/1``), ``chart.png`` and ``chart.svg`` (the
primitive motions as bars on a time axis, grouped by body part), and ``keyframe-N.png`` for
each key posture (the figure with the scene). Every file is first written into a temporary
folder beside ``DIR`` and moved in only when all are done, so a failure leaves no half-written
output. Progress goes to standard error; a summary to standard output (``--json``: the
document itself). Exit 0 with a plan, 1 with the explanation when none exists (``plan.json``
then holds the failure), 2 for bad input.

``posplan demo`` plans the paper's scenario (``posplan/demo/paper_table.toml``, which
``examples/paper_table/task.toml`` links to) into ``./posplan-demo/``. ``posplan explain
TASK.toml`` prints the goal tree of the plan, or for a failure the alternatives tried and
why each failed.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from posplan.task_planning import TaskPlan

#: Where ``posplan demo`` writes.
DEMO_DIR = "posplan-demo"


def add_plan_commands(sub: argparse._SubParsersAction) -> None:
    help_text = "plan a task file's goal and write the plan, its chart and key postures"
    p = sub.add_parser("plan", help=help_text, description=help_text)
    p.add_argument("task", metavar="TASK.toml", help="the task file")
    _planning_options(p)
    p.add_argument("--out", metavar="DIR", required=True, help="the folder to write into")
    p.add_argument("--json", action="store_true", help="print plan.json to standard output")
    p.set_defaults(run=cmd_plan)

    help_text = "plan the paper's scenario (pick up the block under the table) into ./posplan-demo"
    p = sub.add_parser("demo", help=help_text, description=help_text)
    _planning_options(p)
    p.add_argument("--out", metavar="DIR", default=DEMO_DIR, help=f"default: ./{DEMO_DIR}")
    p.add_argument("--json", action="store_true", help="print plan.json to standard output")
    p.set_defaults(run=cmd_demo)

    help_text = "print the goal tree of a task's plan, or why there is none"
    p = sub.add_parser("explain", help=help_text, description=help_text)
    p.add_argument("task", metavar="TASK.toml", help="the task file")
    _planning_options(p)
    p.set_defaults(run=cmd_explain)


def _planning_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--solver",
        metavar="NAME",
        help="the positioner (see `posplan solvers`; default: the task's, scipy-ik)",
    )
    p.add_argument("--seed", type=int, metavar="N", help="the positioner's random seed")
    p.add_argument("--quiet", action="store_true", help="no progress on standard error")


def _progress(args: argparse.Namespace):
    if args.quiet:
        return None
    return lambda line: print(f"  {line}", file=sys.stderr, flush=True)


def _run(task_path: str, args: argparse.Namespace) -> TaskPlan:
    # Imported here: numpy, scipy and matplotlib would slow every other command's start.
    from posplan.task_planning import plan_task
    from posplan.world.taskfile import load_task

    task = load_task(task_path)
    if not args.quiet:
        print(f"planning {task.goal} ({task.path})", file=sys.stderr, flush=True)
    return plan_task(task, solver=args.solver, seed=args.seed, progress=_progress(args))


def cmd_plan(args: argparse.Namespace) -> int:
    out = _check_out(Path(args.out))
    return _plan_into(args.task, out, args)


def cmd_demo(args: argparse.Namespace) -> int:
    from importlib.resources import as_file, files

    out = _check_out(Path(args.out))
    with as_file(files("posplan.demo") / "paper_table.toml") as task:
        return _plan_into(str(task), out, args)


def _plan_into(task_path: str, out: Path, args: argparse.Namespace) -> int:
    plan = _run(task_path, args)
    doc = write_plan(plan, out)
    if args.json:
        sys.stdout.write(json.dumps(doc, indent=1) + "\n")
    else:
        sys.stdout.write(summary(plan, out) + "\n")
    return 0 if plan.ok else 1


def cmd_explain(args: argparse.Namespace) -> int:
    plan = _run(args.task, args)
    if plan.ok:
        sys.stdout.write(f"plan for {plan.task.goal}:\n{plan.result.tree.render()}\n")
        return 0
    sys.stdout.write(plan.explanation.render() + "\n")
    return 1


def _check_out(out: Path) -> Path:
    from posplan.errors import UsageError

    if out.exists() and not out.is_dir():
        raise UsageError(f"{out}: is not a folder; --out names the folder to write into")
    parent = out.resolve().parent
    if not parent.is_dir():
        raise UsageError(f"{out}: its folder {parent} does not exist")
    return out


def write_plan(plan: TaskPlan, out: Path) -> dict[str, Any]:
    """Write ``plan`` into ``out`` all at once; returns the ``plan.json`` document."""
    from posplan.errors import UsageError
    from posplan.motion.chart import draw_chart, part_of_program
    from posplan.schemas.plan_document import plan_document
    from posplan.world.picture import draw_scene

    record = plan.result if plan.ok else plan.explanation
    doc = plan_document(record, plan.task, [k.to_json() for k in plan.keyframes],
                        program=plan.program, stats=plan.stats())  # fmt: skip
    parent = out.resolve().parent
    try:
        staging = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}."))
    except OSError as exc:
        raise UsageError(f"{out}: cannot be written: {exc.strerror}") from None
    try:
        (staging / "plan.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        if plan.ok:
            draw_chart(plan.result.chart, staging / "chart.png", staging / "chart.svg",
                       title=plan.task.goal, part_of=part_of_program(plan.program))  # fmt: skip
            for i, frame in enumerate(plan.keyframes):
                draw_scene(plan.task, frame.pose, staging / f"keyframe-{i}.png")
        _move_in(staging, out)
    except OSError as exc:
        raise UsageError(f"{out}: cannot be written: {exc.strerror}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return doc


def _move_in(staging: Path, out: Path) -> None:
    """Put the staged files in ``out``: the folder renamed into place when it is new, else
    each file replaced, and the files of an earlier plan that this one has not removed.
    """
    if not out.exists():
        staging.rename(out)
        return
    written = {p.name for p in staging.iterdir()}
    for old in out.iterdir():
        if old.name not in written and (old.name in ("plan.json", "chart.png", "chart.svg")
                                        or old.name.startswith("keyframe-")):  # fmt: skip
            old.unlink()
    for p in staging.iterdir():
        p.replace(out / p.name)


def summary(plan: TaskPlan, out: Path) -> str:
    """A few lines for the terminal: the outcome, the motions, the key postures, the files."""
    stats = (f"{plan.seconds:.2f} s, {plan.steps} steps, {plan.backtracks} backtracks, "
             f"{plan.solves} positioner solves")  # fmt: skip
    if not plan.ok:
        return f"no plan for {plan.task.goal} ({stats})\n{plan.explanation.render()}\n" \
               f"wrote {out / 'plan.json'}"  # fmt: skip
    from posplan.planner.writer import pretty

    lines = [f"plan for {plan.task.goal} ({stats})", "motions:"]
    for e in plan.result.chart:
        lines.append(f"  {e.start:5.1f}–{e.end:5.1f} s  {pretty(e.action, max_chars=90)}")
    lines.append("key postures:")
    for i, k in enumerate(plan.keyframes):
        lines.append(f"  keyframe-{i}.png  t = {k.time:.1f} s  {k.label}")
    lines.append(f"wrote {out}/: plan.json, chart.png, chart.svg, "
                 f"{len(plan.keyframes)} key postures")  # fmt: skip
    return "\n".join(lines)
