"""``posplan query`` on single nasty inputs that fuzzing and hand-made tests turned up:
each exits 0, 1 or 2 with one message, never a traceback and never a hang.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time

import pytest
from helpers.query_runner import LIBRARY, PROGRAM, query

# --- single inputs -----------------------------------------------------------------------

PROGRAMS = {
    "fixed": PROGRAM,
    "long": "no prelude.\nq(1).\nr(X) :- q(X), " + ", ".join(f"X > {-i}" for i in range(150)) + ".",
    "mk": "no prelude.\nmk(A, L) :- L = [" + ", ".join(["A"] * 25) + "].\n",
    "nest": "no prelude.\nnest(0, z).\nnest(N, f(T)) :- N > 0, M is N - 1, nest(M, T).\n",
    "is": "no prelude.\nt :- C is C + 1.\nu(X) :- Y is Y * 2, X = Y.\n",
}
VS, NS = ", ".join(f"V{i}" for i in range(40)), ", ".join(str(i) for i in range(40))
UNBOUND = "error: arithmetic: an unbound variable"
# (program, arguments after the file, exit code, stdout, how stderr starts: "" = empty)
SINGLE = [
    # Floats as SWI-Prolog writes them: from 1e15 on, with the fraction kept.
    ("fixed", ["X is 1.0e15 + 0.5"], 0, "X = 1000000000000000.5\n", ""),
    ("fixed", ["X = -1234567890123456.8"], 0, "X = -1234567890123456.8\n", ""),
    # More literals than Python nests blocks (20) or indents (100) in generated code.
    *[("fixed", [", ".join(["p(1)"] * n)], 0, "true\n", "") for n in (21, 40, 120)],
    ("long", ["r(X)"], 0, "X = 1\n", ""),
    # A term of more than 40 nodes (built from a template) over variables already bound.
    ("mk", ["mk(1, L)"], 0, "L = [" + ",".join(["1"] * 25) + "]\n", ""),
    ("mk", [f"f({VS}) = f({NS})"], 0, ", ".join(f"V{i} = {i}" for i in range(40)) + "\n", ""),
    # The error's call chain holds a term 5000 deep.
    ("nest", ["nest(5000, T), nest(N, T)"], 2, "", UNBOUND),
    # A variable first met on both sides of `is`.
    ("is", ["t"], 2, "", UNBOUND),
    ("is", ["u(X)"], 2, "", UNBOUND),
    # What follows a full stop would be clauses of their own: refused, not dropped; a
    # comment at the end is layout.
    *[("fixed", [g], 2, "", "<goal>:1:") for g in ["X = a. p(X)", "p(X). :- dynamic q/1"]],
    *[("fixed", [g, "--max", "1"], 0, "X = 1\n", "") for g in ["p(X) % note", "p(X) # note"]],
    ("fixed", ["X = 'a\\rb', Y = \"c\\0d\""], 0, "X = 'a\\rb', Y = \"c\\u0000d\"\n", ""),
    ("fixed", ["not(not(p(1)))"], 0, "true\n", ""),
    ("fixed", ["p(X)", "--timeout", "nan"], 2, "", "error: --timeout"),
]


@pytest.mark.parametrize(
    ("program", "args", "code", "out", "err"), SINGLE, ids=[a[0][:24] for _, a, *_ in SINGLE]
)
def test_single_inputs(tmp_path, capsys, program, args, code, out, err):
    path = tmp_path / f"{program}.rules"
    path.write_text(PROGRAMS[program] + "\n", encoding="utf-8")
    got_code, got_out, got_err = query(capsys, [str(path), *args])
    assert (got_code, got_out) == (code, out), got_err
    assert got_err.startswith(err) and (err or got_err == ""), got_err


def test_an_integer_of_more_than_4300_digits_is_written(fixed_program, capsys):
    for extra in ([], ["--json"]):
        code, out, err = query(capsys, [str(fixed_program), "X is 2 ** 20000", *extra])
        digits = re.sub(r"\D", "", out)  # 6021 of them, more than Python's str() allows
        assert (code, err, len(digits)) == (0, "", 6021)
        assert digits[:21] == str(2**20000 // 10**6000)
        assert digits[-30:] == str(pow(2, 20000, 10**30)).zfill(30)


def test_unbound_variables_are_ordered_by_age(fixed_program, capsys):
    # SWI-Prolog: the older variable first, so both goals succeed, and in every run.
    for _ in range(5):
        assert query(capsys, [str(fixed_program), "X @< Y"])[0] == 0
        assert query(capsys, [str(fixed_program), "Y @< X"])[0] == 0


def test_a_folder_given_as_a_file_is_called_a_folder(tmp_path, capsys):
    (tmp_path / "rules.d").mkdir()
    code, out, err = query(capsys, [str(tmp_path / "rules.d"), "p(X)"])
    assert (code, out) == (2, "") and "folder" in err.replace(str(tmp_path), ""), err


def test_the_timeout_stops_what_the_engine_cannot_count(tmp_path):
    """Work between two budget checks (a unification or comparison of cyclic terms, a power,
    an error report, writing answers) must still end near ``--timeout``. These run as
    processes: a stuck query cannot be stopped in-process.
    """
    path = tmp_path / "t.rules"
    path.write_text(LIBRARY + "big([" + ",".join(str(i) for i in range(5000)) + "]).\n")
    cases = {
        "two cyclic terms unified": ["X = f(X), Y = f(Y), X = Y"],
        "two cyclic terms compared": ["X = f(X), Y = f(Y), X == Y"],
        "endless answers of growing length": ["app(X, Y, Z)"],
        "a tower of powers": ["X is 10 ** 10 ** 10"],
        "a depth error over a long list": ["big(L), len(L, N)", "--max-depth", "1000"],
    }
    running = {
        name: subprocess.Popen(
            [sys.executable, "-m", "posplan.cli.entry", "query", str(path), *argv]
            + ["--timeout", "1"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env=dict(os.environ, POSPLAN_NO_CACHE="1"),
        )
        for name, argv in cases.items()
    }
    end, stuck = time.monotonic() + 6, []
    for name, proc in running.items():
        try:
            _, err = proc.communicate(timeout=max(end - time.monotonic(), 0.1))
            assert proc.returncode in (0, 2) and "Traceback" not in err, f"{name}: {err}"
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            stuck.append(name)
    assert not stuck, f"still running 6 s after --timeout 1: {stuck}"
