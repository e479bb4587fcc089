"""Running ``posplan query`` in-process under a deadline, and checking what it promises
(exit code 0, 1 or 2, one located message, whole solution lines): shared by the fuzz tests
and the edge-case tests of the command.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import re
import signal
import sys
import threading

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from posplan.cli.main import main

BUDGETS = ["--max-steps", "20000", "--max-depth", "200", "--timeout", "2"]
ERROR_LINE = re.compile(r"(<goal>|[^\s:][^:]*):\d+:\d+: error: |error: ")
WARNINGS_LINE = re.compile(r"\d+ warning\(s\) in the rules; `posplan check` shows them")
SOLUTION_LINE = re.compile(r"true|[A-Z_]\w* = .*")
BUDGET_LINE = re.compile(r"error: the (steps|depth|seconds) budget ")
FUZZ = settings(
    deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
)


class Hung(Exception):
    """The command gave no answer within the test's own deadline."""


def ring(signum, frame):
    raise Hung


@contextlib.contextmanager
def deadline(seconds: float):
    """Raise :class:`Hung` in the main thread after ``seconds`` of wall time."""
    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def stop_stuck_workers() -> None:
    """End the engine threads a hung query left running (they loop in Python bytecode, so an
    exception raised into them stops them) before they eat the memory of the rest of the run.
    """
    for thread in threading.enumerate():
        if thread.name == "posplan-deep" and thread.ident is not None:
            ident = ctypes.c_ulong(thread.ident)
            ctypes.pythonapi.PyThreadState_SetAsyncExc(ident, ctypes.py_object(SystemExit))
            thread.join(2)


def query(capsys, argv: list[str], seconds: float = 3.0) -> tuple[int, str, str]:
    """``posplan query ARGV`` in-process: exit code, stdout, stderr."""
    capsys.readouterr()
    limit, hung = sys.getrecursionlimit(), False
    try:
        with deadline(seconds):
            try:
                code = main(["query", *argv])
            except SystemExit as exc:  # argparse refused an argument
                code = exc.code
    except Hung:  # reported below, once nothing holds the stuck frames
        hung = True
    except Exception as exc:  # what the command line would show as a traceback
        raise AssertionError(f"posplan query {argv!r} raised {type(exc).__name__}") from exc
    finally:
        sys.setrecursionlimit(limit)  # a query raises it; keep it from leaking
    if hung:
        stop_stuck_workers()
        raise AssertionError(f"posplan query {argv!r} hung ({seconds} s)")
    out, err = capsys.readouterr()
    return code, out, err


def check_outcome(argv, code, out, err, as_json: bool, most: int | None = None) -> None:
    """The promises every answer keeps, whatever the input."""
    where = f"posplan query {argv!r}"
    assert code in (0, 1, 2) and "Traceback" not in out + err, f"{where}: exit {code}\n{err}"
    assert out == "" or out.endswith("\n"), f"{where}: a half-written line"
    rows = out.splitlines()
    if code == 2:
        lines = err.splitlines()
        lines = lines[1:] if lines and WARNINGS_LINE.fullmatch(lines[0]) else lines
        assert lines, f"{where}: exit 2 without a message"
        if lines[0].startswith("usage: posplan"):  # argparse: usage, then its error line
            assert out == "" and any(": error: " in line for line in lines[1:]), err
        else:
            assert ERROR_LINE.match(lines[0]), f"{where}: not an error line: {lines[0]!r}"
            if not lines[0].startswith("error: "):  # the goal or a file is wrong: nothing ran
                assert out == "", f"{where}: output before a compile error"
    if code == 1:
        assert out == ("" if as_json else "false\n"), f"{where}: {out!r}"
    assert rows or code != 0, f"{where}: exit 0 without a solution"
    if as_json:
        for answer in map(json.loads, rows):
            assert isinstance(answer, dict), answer
            assert all(re.fullmatch(r"[A-Z_]\w*", k) and type(v) is str for k, v in answer.items())
    elif code != 1:
        bad = [row for row in rows if not SOLUTION_LINE.fullmatch(row)]
        assert not bad, f"{where}: not solution lines: {bad[:3]!r}"
    assert most is None or len(rows) <= most


def nested(leaves: list[str], *shapes: str, ops=("+", "-", "*"), most: int = 4):
    """Terms over ``leaves`` built from ``shapes``: ``list``, ``cons``, ``arith`` (with
    ``ops``) and functor names of two arguments.
    """

    def shape(name: str, k):
        if name == "list":
            return st.lists(k, max_size=3).map(lambda xs: "[" + ", ".join(xs) + "]")
        if name == "cons":
            return st.tuples(k, k).map(lambda t: f"[{t[0]} | {t[1]}]")
        if name == "arith":
            return st.tuples(k, st.sampled_from(ops), k).map(lambda t: f"({t[0]} {t[1]} {t[2]})")
        return st.tuples(k, k).map(lambda t: f"{name}({t[0]}, {t[1]})")

    return st.recursive(
        st.sampled_from(leaves),
        lambda k: st.one_of(*(shape(s, k) for s in shapes)),
        max_leaves=most,
    )


def call(name: str, arity: int, args) -> st.SearchStrategy[str]:
    if not arity:
        return st.just(name)
    return st.lists(args, min_size=arity, max_size=arity).map(lambda a: f"{name}({', '.join(a)})")


LIBRARY = """no prelude.
app([], L, L). app([H | T], L, [H | R]) :- app(T, L, R).
mem(X, [X | _]). mem(X, [_ | T]) :- mem(X, T).
len([], 0). len([_ | T], N) :- len(T, M), N is M + 1.
"""
PROGRAM = (
    LIBRARY
    + r"""p(1). p(2). p(a). loop :- loop. nat(0). nat(N) :- nat(M), N is M + 1.
f(X, Y) :- p(X), Y is X * 2.
w('x y'). w("s"). w(g(_)). w(-0.0).
"""
)
