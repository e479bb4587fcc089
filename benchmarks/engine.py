"""Benchmark: the Horn engine's speed beside SWI-Prolog's (paper §3.1: the resolution that goal
reduction is built on), on the same programs in the same run.

Two classic programs, pure Horn clauses that posplan and SWI-Prolog both read unchanged:

- naive reverse of a 30-element list, in logical inferences per second (LIPS). One nrev30 is
  496 inferences, the classic figure used for both systems; posplan's step counter gives 497
  per run because it also counts the goal itself. Each sample repeats nrev30 for about
  ``--target`` seconds; the report gives the median, least and greatest of ``--samples``
  samples in millions of LIPS, and SWI-Prolog's median over posplan's;
- 8-queens, all 92 solutions, placing one queen per column and checking it against those
  placed so far (no cut, no ``findall``): seconds per full enumeration, median of the samples
  (each again repeating the enumeration for about ``--target`` seconds), and the ratio;
  beside it each system's own count per enumeration: posplan's steps count calls of the
  program's predicates, SWI-Prolog's ``statistics(inferences)`` also the arithmetic tests.

Both ratios, ``swipl_vs_posplan``, say how many times faster SWI-Prolog is.

Times are wall-clock on both sides: ``time.perf_counter`` around ``Engine.run`` (whose per-run
set-up is counted: it is what every query pays), and ``get_time/1`` around a failure-driven
loop inside one ``swipl`` process run with its default flags. The JSON also names the Python
and SWI-Prolog versions and the CPU count; without ``swipl`` its figures are null.

Run it with ``python benchmarks/engine.py`` (about half a minute; ``--target 0.2`` for a quick
look). It measures speed only: it is never part of the test run's pass or fail.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

#: Inferences in one naive reverse of a 30-element list, as the LIPS benchmark counts them.
NREV30_INFERENCES = 496
#: Solutions of the 8-queens problem.
QUEENS8_SOLUTIONS = 92

NREV_RULES = """\
app([], L, L).
app([H | T], L, [H | R]) :- app(T, L, R).

nrev([], []).
nrev([H | T], R) :- nrev(T, RT), app(RT, [H], R).
"""

QUEENS_RULES = """\
queens(N, Qs) :- numlist_(1, N, Ns), place(Ns, [], Qs).

place([], Qs, Qs).
place(Unplaced, Safe, Qs) :-
    sel(Q, Unplaced, Rest),
    no_attack(Q, Safe, 1),
    place(Rest, [Q | Safe], Qs).

no_attack(_, [], _).
no_attack(Q, [Q1 | Qs], D) :-
    Q =\\= Q1 + D,
    Q =\\= Q1 - D,
    D1 is D + 1,
    no_attack(Q, Qs, D1).

numlist_(N, N, [N]).
numlist_(I, N, [I | T]) :- I < N, J is I + 1, numlist_(J, N, T).

sel(X, [X | T], T).
sel(X, [H | T], [H | R]) :- sel(X, T, R).
"""

NREV_LIST = "[" + ", ".join(str(i) for i in range(1, 31)) + "]"

#: The SWI-Prolog side: calibrate a loop to about Target seconds, time Samples runs of it
#: and print one JSON object. Numbers and lists of floats written by ~w are valid JSON.
SWIPL_DRIVER = """\
nrev_loop(N, T) :-
    numlist(1, 30, L),
    get_time(T0), ( between(1, N, _), nrev(L, _), fail ; true ), get_time(T1),
    T is T1 - T0.

queens_loop(N, T) :-
    get_time(T0), ( between(1, N, _), queens(8, _), fail ; true ), get_time(T1),
    T is T1 - T0.

% runs_for(Loop, Target, N): N repetitions of Loop take about Target seconds.
runs_for(Loop, Target, N) :- runs_for(Loop, Target, 1, N).
runs_for(Loop, Target, N0, N) :-
    call(Loop, N0, T),
    (   T >= Target / 10
    ->  N is max(1, round(N0 * Target / T))
    ;   N1 is N0 * 2, runs_for(Loop, Target, N1, N)
    ).

samples(Loop, N, Samples, Ts) :-
    findall(T, (between(1, Samples, _), garbage_collect, call(Loop, N, T)), Ts).

bench(Target, Samples) :-
    current_prolog_flag(version_data, swi(Ma, Mi, Pa, _)),
    nrev([1, 2, 3], [3, 2, 1]),
    statistics(inferences, I0), aggregate_all(count, queens(8, _), Count),
    statistics(inferences, I1), QI is I1 - I0,
    runs_for(nrev_loop, Target, NN), samples(nrev_loop, NN, Samples, NTs),
    runs_for(queens_loop, Target, QN), samples(queens_loop, QN, Samples, QTs),
    format('{"version": "~w.~w.~w", "queens_solutions": ~w, ', [Ma, Mi, Pa, Count]),
    format('"queens_inferences": ~w, ', [QI]),
    format('"nrev_runs": ~w, "nrev_seconds": ~w, ', [NN, NTs]),
    format('"queens_runs": ~w, "queens_seconds": ~w}~n', [QN, QTs]).
"""


def _engine(rules: str):
    from posplan.compiler.compile import compile_text
    from posplan.engine.engine import Engine
    from posplan.engine.errors import Budgets

    # No prelude: the benchmark is pure Horn and needs none of the motion vocabulary.
    program = compile_text("no prelude.\n" + rules)
    return program, Engine(program, Budgets(steps=10**12, depth=100_000, seconds=1e9))


def _runs_for(loop: Callable[[int], float], target: float) -> int:
    """How many repetitions of ``loop`` take about ``target`` seconds."""
    n = 1
    while True:
        seconds = loop(n)
        if seconds >= target / 10:
            return max(1, round(n * target / seconds))
        n *= 2


def _samples(loop: Callable[[int], float], n: int, samples: int) -> list[float]:
    times = []
    for _ in range(samples):
        gc.collect()  # start each sample clean: no garbage left by the last one
        times.append(loop(n))
    return times


def posplan_nrev(target: float, samples: int) -> dict[str, object]:
    """Seconds for ``samples`` samples of repeated nrev30 runs, and the steps of one run."""
    from posplan.engine.query import compile_goal
    from posplan.engine.runtime import Ref

    program, engine = _engine(NREV_RULES)
    answer = next(engine.solve_text(f"nrev({NREV_LIST}, R)"))["R"]
    if answer != "[" + ",".join(str(i) for i in range(30, 0, -1)) + "]":
        raise SystemExit(f"posplan's nrev30 gave {answer}")
    goal = compile_goal(program, f"nrev({NREV_LIST}, R)")
    fn = engine.compile_goal(goal)
    refs = [Ref() for _ in range(goal.clause.nvars)]
    run = engine.run

    def loop(n: int) -> float:
        start = time.perf_counter()
        for _ in range(n):
            gen = run(fn(*refs, 0), refs)
            next(gen)  # the first (only) solution; closing undoes its bindings
            gen.close()
        return time.perf_counter() - start

    loop(1)
    steps = engine.ns["STEPS"]
    n = _runs_for(loop, target)
    return {"runs": n, "seconds": _samples(loop, n, samples), "steps_per_run": steps}


def posplan_queens(target: float, samples: int) -> dict[str, object]:
    """Seconds for ``samples`` samples of repeated 8-queens enumerations."""
    from posplan.engine.query import compile_goal
    from posplan.engine.runtime import Ref

    program, engine = _engine(QUEENS_RULES)
    goal = compile_goal(program, "queens(8, Qs)")
    fn = engine.compile_goal(goal)
    refs = [Ref() for _ in range(goal.clause.nvars)]
    count = sum(1 for _ in engine.run(fn(*refs, 0), refs))
    steps = engine.ns["STEPS"]
    if count != QUEENS8_SOLUTIONS:
        raise SystemExit(f"posplan found {count} solutions of 8-queens")

    def loop(n: int) -> float:
        start = time.perf_counter()
        for _ in range(n):
            for _ in engine.run(fn(*refs, 0), refs):
                pass
        return time.perf_counter() - start

    n = _runs_for(loop, target)
    return {
        "runs": n,
        "seconds": _samples(loop, n, samples),
        "solutions": count,
        "steps_per_enumeration": steps,
    }


def swipl_bench(folder: Path, target: float, samples: int) -> dict[str, object] | None:
    """SWI-Prolog's timings of the same programs (None without swipl)."""
    swipl = shutil.which("swipl")
    if swipl is None:
        return None
    path = folder / "engine_bench.pl"
    path.write_text(NREV_RULES + QUEENS_RULES + SWIPL_DRIVER, encoding="utf-8")
    out = subprocess.run(
        [swipl, "-q", "-g", f"bench({target}, {samples})", "-t", "halt", str(path)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    report = json.loads(out.stdout.strip().splitlines()[-1])
    if report["queens_solutions"] != QUEENS8_SOLUTIONS:
        raise SystemExit(f"SWI-Prolog found {report['queens_solutions']} solutions of 8-queens")
    return report


def _mlips(runs: int, seconds: list[float]) -> dict[str, float]:
    rates = [NREV30_INFERENCES * runs / s / 1e6 for s in seconds]
    return {
        "median": round(statistics.median(rates), 3),
        "min": round(min(rates), 3),
        "max": round(max(rates), 3),
    }


def _per_run(runs: int, seconds: list[float]) -> dict[str, float]:
    per = [s / runs for s in seconds]
    return {
        "median": round(statistics.median(per), 6),
        "min": round(min(per), 6),
        "max": round(max(per), 6),
    }


def _swipl_version() -> str | None:
    swipl = shutil.which("swipl")
    if swipl is None:
        return None
    out = subprocess.run([swipl, "--version"], capture_output=True, text=True, check=False)
    found = re.search(r"version\s+(\S+)", out.stdout)
    return found[1] if found else out.stdout.strip() or None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--target", type=float, default=1.0, help="seconds per sample")
    parser.add_argument("--samples", type=int, default=7, help="samples per measurement")
    args = parser.parse_args(argv)
    nrev = posplan_nrev(args.target, args.samples)
    queens = posplan_queens(args.target, args.samples)
    with tempfile.TemporaryDirectory(prefix="posplan-bench-") as tmp:
        swi = swipl_bench(Path(tmp), args.target, args.samples)
    nrev_out: dict[str, object] = {
        "inferences_per_run": NREV30_INFERENCES,
        "posplan_steps_per_run": nrev["steps_per_run"],
        "posplan_runs_per_sample": nrev["runs"],
        "posplan_mlips": _mlips(nrev["runs"], nrev["seconds"]),
        "swipl_runs_per_sample": None,
        "swipl_mlips": None,
        "swipl_vs_posplan": None,
    }
    queens_out: dict[str, object] = {
        "solutions": queens["solutions"],
        "posplan_steps_per_enumeration": queens["steps_per_enumeration"],
        "posplan_enumerations_per_sample": queens["runs"],
        "posplan_seconds": _per_run(queens["runs"], queens["seconds"]),
        "swipl_inferences_per_enumeration": None,
        "swipl_enumerations_per_sample": None,
        "swipl_seconds": None,
        "swipl_vs_posplan": None,
    }
    if swi is not None:
        nrev_out["swipl_runs_per_sample"] = swi["nrev_runs"]
        nrev_out["swipl_mlips"] = swipl_mlips = _mlips(swi["nrev_runs"], swi["nrev_seconds"])
        nrev_out["swipl_vs_posplan"] = round(
            swipl_mlips["median"] / nrev_out["posplan_mlips"]["median"],
            1,  # type: ignore[index]
        )
        queens_out["swipl_inferences_per_enumeration"] = swi["queens_inferences"]
        queens_out["swipl_enumerations_per_sample"] = swi["queens_runs"]
        queens_out["swipl_seconds"] = swi_s = _per_run(swi["queens_runs"], swi["queens_seconds"])
        queens_out["swipl_vs_posplan"] = round(
            queens_out["posplan_seconds"]["median"] / swi_s["median"],
            1,  # type: ignore[index]
        )
    report = {
        "python": sys.version.split()[0],
        "swipl": swi["version"] if swi is not None else _swipl_version(),
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "samples": args.samples,
        "target_seconds_per_sample": args.target,
        "nrev30": nrev_out,
        "queens8_all": queens_out,
    }
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
