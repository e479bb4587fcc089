"""Benchmark: executing plans as motion with feedback (issue 15; paper §3.1, the execution box
of figure 3; §3.2, the fall-back to a joint-space path planner).

    python benchmarks/execute.py [--seed 15] [--count 12] [--kinds a,b] [--fps 30]
                                 [--jobs 1] [--only NAME ...]

Plans and executes every example task file (``examples/*/*.toml`` and the demo's
``posplan/demo/paper_table.toml``, each file once; ``--only`` picks examples by name, such as
``floor_object`` or ``shelf/reachable``) and ``--count`` tasks of :mod:`scene_tasks`
(``--seed``, ``--kinds``; by default the feasible kinds and their mesh variants, as
infeasible tasks have no plan to execute), each in a worker process, ``--jobs`` at once; and
prints one JSON object (progress goes to stderr)::

    {"fps": 30, "tasks": [{"task", "kind", "status", "plan_s",
                           "execution": {"status", "reason", "motion_s", "frames",
                                         "compute_s", "motion_per_compute",
                                         "frame_solve_ms": {"median", "p95"},
                                         "frame_evaluations": {"median", "mean", "p95"},
                                         "cycles": {"count", "kinds", "median_ms"},
                                         "joint_space": {"cycles", "ok", "median_ms"}},
                           "physics": {"frames", "worst_foot_slide_mm", "least_clearance_mm",
                                       "least_balance_margin_mm", "fastest_joint",
                                       "fastest_joint_share_of_peak", "problems",
                                       "first_problem"}}, ...],
     "summary": {...}}

``status`` is how planning ended (``planned``, ``no_plan``, ``error``, ``crash``); a task
without a plan has ``execution`` and ``physics`` null. ``motion_s`` is the executed motion's
duration [s] (up to the stop, for one that stopped) and ``compute_s`` the time execution
took to compute it [s] (:class:`posplan.motion.executed.Execution`); ``motion_per_compute``
their ratio (the target: at least 10, a 7 s motion executed in under 0.7 s on a 2-core
machine); ``frame_solve_ms`` the per-frame positioner's time [ms], and
``frame_evaluations`` its work in evaluations of the potentials (the measure a loaded or
noisy machine does not change; one evaluation is timed by ``benchmarks/evaluate.py``);
``cycles`` the replanning
cycles, by kind, with the median latency [ms]; ``joint_space`` the cycles that fell back to
the joint-space path planner, how many found a path, and their median time [ms]. ``physics``
is :func:`motion_checks.check_motion` on the ``plan.json`` document ``posplan plan`` writes
(built here as :func:`posplan.cli.plan.write_plan` builds it), for pick-up goals: the worst
foot slide, the least clearance and the least balance margin over all frames [mm], the
fastest joint's speed as a share of its published peak, and the number of problems (an
execution that stopped is one). The summary gives medians over the executed tasks, the share
executed whole and the joint-space fall-back's success rate.

It measures only: it is never part of the test run's pass or fail.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "posplan" / "demo" / "paper_table.toml"
#: The object of a pick-up goal, as the task file's goal names it.
PICK_UP = re.compile(r"^\s*pick-up\(\s*[\w-]+\s*,\s*([\w-]+)")


def examples() -> dict[str, Path]:
    """Every example task file by name (its folder, and the file's stem unless it is
    ``task``), each file once: the demo's scenario is ``paper_table``.
    """
    found: dict[str, Path] = {}
    seen: set[Path] = set()
    for path in [*sorted((ROOT / "examples").glob("*/*.toml")), DEMO]:
        real = path.resolve()
        if real in seen:
            continue
        seen.add(real)
        name = "paper_table" if real == DEMO.resolve() else path.parent.name
        if path.stem != "task" and real != DEMO.resolve():
            name += f"/{path.stem}"
        found[name] = path
    return found


def _ms(seconds: Iterable[float]) -> dict[str, float | None]:
    """The median and 95th percentile of ``seconds``, in ms to a hundredth (None if none)."""
    values = np.asarray(list(seconds), dtype=float) * 1000.0
    if values.size == 0:
        return {"median": None, "p95": None}
    return {
        "median": round(float(np.median(values)), 2),
        "p95": round(float(np.percentile(values, 95)), 2),
    }


def _median(values: Iterable[float | None], digits: int = 4) -> float | None:
    kept = [v for v in values if v is not None]
    return round(statistics.median(kept), digits) if kept else None


def _work(counts: Iterable[int]) -> dict[str, float | None]:
    """The median, mean and 95th percentile of per-frame evaluation counts."""
    values = np.asarray(list(counts), dtype=float)
    if not len(values):
        return {"median": None, "mean": None, "p95": None}
    return {
        "median": round(float(np.median(values)), 1),
        "mean": round(float(values.mean()), 1),
        "p95": round(float(np.percentile(values, 95)), 1),
    }


def execution_figures(execution: Any) -> dict[str, Any]:
    """The figures of one :class:`~posplan.motion.executed.Execution`."""
    cycles = execution.cycles
    joint = [c for c in cycles if c.kind == "joint-space"]
    compute = execution.compute_seconds
    return {
        "status": execution.status,
        "reason": execution.reason,
        "motion_s": round(execution.duration, 3),
        "frames": len(execution.frames),
        "compute_s": round(compute, 3),
        "motion_per_compute": round(execution.duration / compute, 2) if compute > 0 else None,
        "frame_solve_ms": _ms(execution.solve_seconds),
        "frame_evaluations": _work(execution.solve_evaluations),
        "cycles": {
            "count": len(cycles),
            "kinds": dict(Counter(c.kind for c in cycles)),
            "median_ms": _median((1000.0 * c.seconds for c in cycles), 2),
        },
        "joint_space": {
            "cycles": len(joint),
            "ok": sum(c.ok for c in joint),
            "median_ms": _median((1000.0 * c.seconds for c in joint), 2),
        },
    }


def measure(job: dict[str, Any]) -> dict[str, Any]:
    """Plan and execute one task (in a worker process) and check its motion."""
    from motion_checks import check_motion

    from posplan import PosplanError, load_task, plan_task
    from posplan.pipeline.plan_document import plan_document

    out: dict[str, Any] = {"task": job["name"], "kind": job["kind"], "status": "error"}
    out |= {"plan_s": None, "execution": None, "physics": None, "first_line": ""}
    try:
        task = load_task(job["path"])
        plan = plan_task(task, fps=job["fps"])
        out["plan_s"] = round(plan.seconds, 3)
        out["status"] = "planned" if plan.ok else "no_plan"
        if not plan.ok:
            out["first_line"] = plan.explanation.render().splitlines()[0]
        if plan.execution is None:
            return out
        out["execution"] = execution_figures(plan.execution)
        item = job["item"] or _item(task.goal)
        if item is None:
            return out
        doc = plan_document(
            plan.result,
            task,
            [k.to_json() for k in plan.keyframes],
            program=plan.program,
            stats=plan.stats(),
            execution=plan.execution.to_json(),
            motions=plan.motions,
        )
        report = check_motion(json.loads(json.dumps(doc)), job["path"], item)
        out["physics"] = report.figures() | {
            "problems": len(report.problems),
            "first_problem": report.problems[0] if report.problems else None,
        }
    except PosplanError as exc:  # what `posplan plan` reports with exit 2
        out["first_line"] = str(exc).splitlines()[0]
    except Exception as exc:  # a crash: recorded, and the benchmark goes on
        last = traceback.format_exc().strip().splitlines()[-1]
        out["status"], out["first_line"] = "crash", f"{type(exc).__name__}: {last}"
    return out


def _item(goal: Any) -> str | None:
    from posplan.compiler.writer import term_text

    text = goal if isinstance(goal, str) else term_text(goal)
    found = PICK_UP.match(text)
    return found.group(1) if found else None


def summary(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians over the executed tasks, the share executed whole, and the joint-space
    fall-back over all of them.
    """
    runs = [r["execution"] for r in results if r["execution"] is not None]
    physics = [r["physics"] for r in results if r["physics"] is not None]
    joint = [r["joint_space"] for r in runs]
    tried, found = sum(j["cycles"] for j in joint), sum(j["ok"] for j in joint)

    def med(rows: list[dict[str, Any]], key: str, digits: int = 3) -> float | None:
        return _median((row[key] for row in rows), digits)

    return {
        "tasks": len(results),
        "planned": sum(r["status"] == "planned" for r in results),
        "executed": len(runs),
        "complete_share": round(sum(r["status"] == "complete" for r in runs) / len(runs), 3)
        if runs
        else None,
        "median_motion_s": med(runs, "motion_s"),
        "median_compute_s": med(runs, "compute_s"),
        "median_motion_per_compute": med(runs, "motion_per_compute", 2),
        "median_frame_solve_ms": _median((r["frame_solve_ms"]["median"] for r in runs), 2),
        "median_frame_solve_p95_ms": _median((r["frame_solve_ms"]["p95"] for r in runs), 2),
        "median_frame_evaluations": _median((r["frame_evaluations"]["mean"] for r in runs), 1),
        "median_cycles": _median((r["cycles"]["count"] for r in runs), 1),
        "median_cycle_ms": _median((r["cycles"]["median_ms"] for r in runs), 2),
        "cycle_kinds": dict(sum((Counter(r["cycles"]["kinds"]) for r in runs), Counter())),
        "joint_space": {
            "tasks": sum(j["cycles"] > 0 for j in joint),
            "cycles": tried,
            "ok": found,
            "success_rate": round(found / tried, 3) if tried else None,
            "median_ms": _median((j["median_ms"] for j in joint), 2),
        },
        "median_worst_foot_slide_mm": med(physics, "worst_foot_slide_mm", 1),
        "worst_foot_slide_mm": max((p["worst_foot_slide_mm"] for p in physics), default=None),
        "median_least_clearance_mm": med(physics, "least_clearance_mm", 1),
        "least_clearance_mm": min((p["least_clearance_mm"] for p in physics), default=None),
        "median_least_balance_margin_mm": med(physics, "least_balance_margin_mm", 1),
        "least_balance_margin_mm": min(
            (p["least_balance_margin_mm"] for p in physics), default=None
        ),
        "without_problems": sum(p["problems"] == 0 for p in physics),
        "checked": len(physics),
    }


def jobs_of(args: argparse.Namespace, scratch: Path) -> list[dict[str, Any]]:
    """The examples asked for, then the generated tasks, as jobs for :func:`measure`."""
    from scene_tasks import generate

    known = examples()
    names = args.only or list(known)
    jobs = [
        {"name": n, "kind": "example", "path": str(known[n]), "item": None, "fps": args.fps}
        for n in names
    ]
    if args.count > 0:
        print(f"generating {args.count} tasks in {scratch} ...", file=sys.stderr, flush=True)
        for t in generate(scratch, args.seed, args.count, args.kinds):
            jobs.append({"name": t.id, "kind": t.kind, "path": t.path, "item": t.item})
            jobs[-1]["fps"] = args.fps
    return jobs


def run(jobs: list[dict[str, Any]], workers: int) -> list[dict[str, Any]]:
    """Every job measured, ``workers`` at once (1: in this process); results in job order."""
    results: list[dict[str, Any] | None] = [None] * len(jobs)

    def told(i: int, r: dict[str, Any]) -> None:
        results[i] = r
        ex = r["execution"] or {}
        line = f"{r['task']:28s} {r['status']:8s} {ex.get('status', '-'):9s}"
        if ex:
            line += f" {ex['motion_s']:5.2f} s of motion in {ex['compute_s']:6.2f} s"
        print(line, file=sys.stderr, flush=True)

    if workers <= 1:
        for i, job in enumerate(jobs):
            told(i, measure(job))
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            started = {pool.submit(measure, job): i for i, job in enumerate(jobs)}
            for future in as_completed(started):
                told(started[future], future.result())
    return [r for r in results if r is not None]


def main(argv: list[str] | None = None) -> int:
    from scene_infeasible import INFEASIBLE
    from scene_tasks import KINDS

    feasible = [k for k in KINDS if k not in INFEASIBLE]
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=15)
    parser.add_argument("--count", type=int, default=12, help="generated tasks (0: none)")
    parser.add_argument("--kinds", default=",".join(feasible), help="comma-separated kinds")
    parser.add_argument("--fps", type=float, default=30.0, help="frames a second")
    parser.add_argument("--jobs", type=int, default=1, help="tasks measured at once")
    parser.add_argument(
        "--only", action="append", metavar="NAME", help=f"examples: {', '.join(examples())}"
    )
    args = parser.parse_args(argv)
    kinds = tuple(k for k in args.kinds.split(",") if k)
    unknown = [k for k in kinds if k not in KINDS]
    if unknown or not kinds:
        parser.error(
            f"unknown kind {unknown[0]!r}; kinds: {', '.join(KINDS)}" if unknown else "no kinds"
        )
    args.kinds = kinds
    missing = [n for n in args.only or () if n not in examples()]
    if missing:
        parser.error(f"unknown example {missing[0]!r}; examples: {', '.join(examples())}")
    if not 0 < args.fps <= 240:
        parser.error(f"--fps {args.fps:g}: must be more than 0 and at most 240")
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="posplan-execute-") as scratch:
        results = run(jobs_of(args, Path(scratch)), args.jobs)
    doc = {
        "fps": args.fps,
        "seed": args.seed,
        "tasks": results,
        "summary": summary(results),
        "seconds": round(time.perf_counter() - started, 1),
        "machine": {"cpus": os.cpu_count()},
    }
    print(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
