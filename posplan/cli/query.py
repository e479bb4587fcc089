"""``posplan query FILE... GOAL``: the solutions of a pure Horn goal, in Prolog's order
(paper §2.3: rules are Horn clauses; §3.1: queries are answered against them).

Text output is one line per solution (``X = [1,2], Y = a``, or ``true``) and ``false`` when
there is none; ``--json`` prints one JSON object per solution mapping each variable of the
goal to its value as Prolog text. Exit 0 with a solution, 1 without, 2 for bad input or an
exhausted budget. This is also how other programs embed the engine from the shell.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from posplan.cli.arguments import (
    EXIT_NO,
    EXIT_OK,
    RULES_PATH_HELP,
    Subparsers,
    add_command,
    add_json_option,
    add_path_option,
    positive_whole_number,
)
from posplan.compiler import check_rules
from posplan.compiler.json_io import read_program_file
from posplan.compiler.program import Program
from posplan.engine.answers import answer_texts
from posplan.engine.deep import run_deep
from posplan.engine.engine import Engine
from posplan.engine.errors import BudgetExceeded, Budgets
from posplan.engine.query import CompiledGoal, compile_goal
from posplan.errors import SourceError, UsageError


def add_query_command(sub: Subparsers) -> None:
    """Add ``query`` to the ``posplan`` command's subparsers."""
    help_text = "enumerate the solutions of a pure Horn goal over rule files"
    p = add_command(sub, "query", help_text, cmd_query)
    p.add_argument(
        "items",
        nargs="+",
        metavar="FILE... GOAL",
        help=".rules or Prolog files, or one compiled program (.json), then a goal: 'app(X, Y)'",
    )
    p.add_argument("--max", type=positive_whole_number, metavar="N", help="stop after N solutions")
    add_json_option(p, "one JSON object per solution")
    add_path_option(p, RULES_PATH_HELP)
    p.add_argument(
        "--max-steps",
        type=positive_whole_number,
        default=Budgets.steps,
        metavar="N",
        help=f"inference budget (default {Budgets.steps:,})",
    )
    p.add_argument(
        "--max-depth",
        type=positive_whole_number,
        default=Budgets.depth,
        metavar="N",
        help=f"nesting budget (default {Budgets.depth:,})",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=Budgets.seconds,
        metavar="S",
        help=f"wall-time budget in seconds (default {Budgets.seconds:g})",
    )


def cmd_query(args: argparse.Namespace) -> int:
    started = time.perf_counter()  # --timeout covers reading and compiling the rules too
    *files, goal = args.items
    if not args.timeout > 0:  # also refuses nan
        raise UsageError("--timeout must be more than 0 seconds")
    if args.timeout == float("inf"):
        raise UsageError("--timeout must be a finite number of seconds")
    if Path(goal).suffix in (".rules", ".pl") and Path(goal).exists():
        raise UsageError(f"{goal} is a file: name the goal after the files, in quotes")
    for name in files:
        if not Path(name).exists():  # a folder or an unreadable file: read_source says so
            hint = " (the goal comes last)" if "(" in name or " " in name else ""
            raise UsageError(f"{name}: no such file{hint}")
    with _compile_clock(args.timeout):
        program = _load_program(files, args.path)
    compiled = compile_goal(program, goal)
    budgets = Budgets(args.max_steps, args.max_depth, args.timeout)
    return run_deep(lambda: _enumerate(Engine(program, budgets, started), compiled, args))


@contextmanager
def _compile_clock(seconds: float) -> Iterator[None]:
    """``--timeout`` bounds reading and compiling the rules too: an interval timer raises
    :class:`BudgetExceeded` in whichever stage is running when it fires (the parser, the
    linker, the cache: all Python code, whose ``finally`` blocks then clean up). The
    engine's own clock, started with the command, takes over from there.
    """
    in_main = threading.current_thread() is threading.main_thread()  # signals go there only
    if not hasattr(signal, "setitimer") or not in_main or signal.getitimer(signal.ITIMER_REAL)[0]:
        yield  # no timer, or the caller's own alarm is running: it is theirs to keep
        return

    def expired(signum: int, frame: object) -> None:
        raise BudgetExceeded("seconds", seconds, "", "reading and compiling the rules")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _load_program(files: list[str], search_path: list[str]) -> Program:
    """The program of rule files, or of one compiled program (``posplan compile -o``),
    which is untrusted input read field by field (DESIGN.md §5).
    """
    if any(Path(name).suffix == ".json" for name in files):
        if len(files) != 1:
            raise UsageError("a compiled program (.json) is queried alone, without rule files")
        return read_program_file(files[0])
    result = check_rules(files, search_path=search_path)
    if result.program is None:
        raise SourceError(result.diagnostics)
    warnings = [d for d in result.diagnostics if d.severity != "error"]
    if warnings:
        print(
            f"{len(warnings)} warning(s) in the rules; `posplan check` shows them",
            file=sys.stderr,
        )
    return result.program


def _enumerate(engine: Engine, compiled: CompiledGoal, args: argparse.Namespace) -> int:
    count = 0
    out = sys.stdout
    for values in engine.solve(compiled):
        answer = answer_texts(compiled.clause, values)
        if args.json:
            out.write(json.dumps(answer) + "\n")
        else:
            out.write((", ".join(f"{k} = {v}" for k, v in answer.items()) or "true") + "\n")
        out.flush()
        count += 1
        if args.max is not None and count >= args.max:
            break
    if count == 0 and not args.json:
        out.write("false\n")
    return EXIT_OK if count else EXIT_NO
