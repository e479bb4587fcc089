"""``posplan query`` under fuzzing (paper §3.1: queries answered against the rules).

Random goal texts over an alphabet of Prolog tokens, random small programs with random goals,
and random pure programs compared with SWI-Prolog on posplan's own Prolog export. Whatever
the input, the command exits 0 (solutions), 1 (none) or 2 (bad input or a budget) with one
message that starts with its place (``<goal>:1:5: error:``, ``file:3:1: error:``) or with
``error:``, never a traceback, and writes only whole solution lines (DESIGN.md §10). The
single inputs that fuzzing turned up are pinned in test_query_edge_cases.py.
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

from engine.test_differential import DRIVER
from helpers.query_runner import (
    BUDGET_LINE,
    BUDGETS,
    FUZZ,
    LIBRARY,
    call,
    check_outcome,
    nested,
    query,
)
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from posplan.compiler.compile import compile_rules
from posplan.compiler.prolog import program_to_prolog
from posplan.engine.answers import answer_names
from posplan.engine.query import compile_goal

# --- (a) random goal texts against a fixed program -----------------------------------------

ATOMS = ["a", "b", "p", "app", "f", "[]", "'x y'", "'it''s'", "'a\\rb'", "'é'", '"s"', '"q\\"t"']
VARIABLES = ["X", "Y", "Z", "_", "_A", "Xs"]
NUMBERS = ["0", "1", "-1", "2", "2.5", "-0.0", "1e3", "1.0e400", "12345678901234567890"]
COMPARISONS = ["=", "\\=", "==", "\\==", "is", "<", ">", "=<", ">=", "=:=", "=\\=", "@<"]
PUNCTUATION = ["(", ")", ",", "[", "]", "|", "."]
# No `**` or `^` here: a tower of powers is a number no machine holds (tested on its own).
OPERATORS = ["+", "-", "*", "/", "//", "mod", "\\+", "?", "not"]
QUOTES_AND_COMMENTS = ["'", '"', "%", "#", "/*"]
CLAUSE_SYNTAX = [":-", ";", "!", "=>", "\n"]
#: A non-ASCII letter, and the names of the fixed program's endless predicates.
ODD_WORDS = ["é", "loop", "nat"]
TOKENS = [
    *ATOMS,
    *VARIABLES,
    *NUMBERS,
    *COMPARISONS,
    *PUNCTUATION,
    *OPERATORS,
    *QUOTES_AND_COMMENTS,
    *CLAUSE_SYNTAX,
    *ODD_WORDS,
]
CALLS = [("p", 1), ("app", 3), ("f", 2), ("loop", 0), ("nat", 1), ("w", 1), ("p", 2), ("no", 1)]

terms = nested(
    VARIABLES + ATOMS + NUMBERS,
    "list",
    "cons",
    "arith",
    "f",
    "'q r'",
    ops=("+", "-", "*", "/", "//", "mod"),
    most=6,
)
powers = st.tuples(
    st.sampled_from(["2", "-2", "2.5", "0", "X"]),
    st.sampled_from(["**", "^"]),
    st.sampled_from(["0", "3", "-1", "0.5", "100"]),
).map(" ".join)
calls = st.sampled_from(CALLS).flatmap(lambda c: call(*c, terms))
literals = st.one_of(
    calls,
    calls.map(lambda c: "\\+ " + c),
    st.tuples(terms | powers, st.sampled_from(COMPARISONS), terms | powers).map(" ".join),
)


@st.composite
def goal_texts(draw) -> str:
    kind = draw(st.sampled_from(["goal", "soup", "mutated"]))
    if kind == "soup":
        joint = draw(st.sampled_from([" ", ""]))
        return joint.join(draw(st.lists(st.sampled_from(TOKENS), max_size=12)))
    text = ", ".join(draw(st.lists(literals, min_size=1, max_size=3)))
    if kind == "mutated":  # a token dropped in, or a stretch cut out
        i = draw(st.integers(0, len(text)))
        if draw(st.booleans()):
            return text[:i] + draw(st.sampled_from(TOKENS)) + text[i:]
        return text[:i] + text[i + draw(st.integers(1, 4)) :]
    return text


def fuzz_once(capsys, path: Path, goal: str, as_json: bool, most: int | None) -> str:
    argv = [str(path), goal, *BUDGETS, *(["--json"] if as_json else [])]
    argv += ["--max", str(most)] if most else []
    code, out, err = query(capsys, argv)
    event(f"exit {code}")
    check_outcome(argv, code, out, err, as_json, most)
    return err


@settings(FUZZ, max_examples=250)
@given(goal=goal_texts(), as_json=st.booleans(), most=st.none() | st.integers(1, 3))
def test_random_goal_texts_get_an_answer_or_one_message(fixed_program, capsys, goal, as_json, most):
    err = fuzz_once(capsys, fixed_program, goal, as_json, most)  # checks every promise
    assert "Traceback" not in err


# --- (b) random small programs with random goals -------------------------------------------

PREDICATES = {"p": 1, "q": 2, "r": 2, "s": 1}
CONSTANTS = ["0", "1", "2", "a", "b", "[]", "[1, 2]", "f(a)", "'x y'", "2.5"]


@st.composite
def program_literal(draw, variables: list[str]) -> str:
    term = nested(variables + CONSTANTS, "cons", "list", "f")
    arith = nested(
        variables + ["0", "1", "2", "3", "2.5"], "arith", ops=("+", "-", "*", "//", "mod", "/")
    )
    kind = draw(st.sampled_from(["call", "call", "neg", "=", "\\=", "==", "is", "<"]))
    if kind in ("call", "neg"):
        name = draw(st.sampled_from(sorted(PREDICATES)))
        return ("\\+ " if kind == "neg" else "") + draw(call(name, PREDICATES[name], term))
    if kind == "is":
        return f"{draw(st.sampled_from(variables))} is {draw(arith)}"
    if kind == "<":
        return f"{draw(arith)} {draw(st.sampled_from(['<', '=<', '>', '=:=']))} {draw(arith)}"
    return f"{draw(st.sampled_from(variables))} {kind} {draw(term)}"


@st.composite
def programs(draw) -> str:
    lines = ["no prelude."]
    for name, arity in PREDICATES.items():
        for _ in range(draw(st.integers(1, 3))):
            head = draw(call(name, arity, nested(["A", "B", "C", "_", *CONSTANTS], "cons", "f")))
            body = draw(st.lists(program_literal(["A", "B", "C"]), max_size=3))
            lines.append(head + (" :- " + ", ".join(body) if body else "") + ".")
    return "\n".join(lines) + "\n"


@settings(FUZZ, max_examples=50)
@given(
    program=programs(),
    goal=st.lists(program_literal(["X", "Y", "Z"]), min_size=1, max_size=2).map(", ".join),
    as_json=st.booleans(),
    most=st.none() | st.integers(1, 5),
)
def test_random_programs_and_goals_keep_the_promises(
    tmp_path_factory, capsys, program, goal, as_json, most
):
    path = tmp_path_factory.getbasetemp() / "random.rules"
    path.write_text(program, encoding="utf-8")
    err = fuzz_once(capsys, path, goal, as_json, most)
    assert not err.startswith(f"{path}:"), f"a generated program was refused:\n{program}{err}"


# --- (c) random pure programs against SWI-Prolog -------------------------------------------

PURE = ["0", "1", "2", "a", "b", "[]", "[a]", "[1, 2]", "'x y'", "'B'", '"s"', "-1"]
ARITH_TESTS = ["<", "=<", ">=", "=:=", "=\\="]
CALLABLE = {"e": 2, "v": 1, "app": 3, "mem": 2, "len": 2, "r": 2, "s": 1}
MOST = 30
# SWI-Prolog's inference limit does not count the work of unifying long terms (a goal such
# as `app(X, X, Y), r([], Y)` grows its lists without end), so a time limit guards it too.
FUZZ_DRIVER = (
    DRIVER
    + f""":- use_module(library(time)).
fuzz_report(Q, Vs) :-
    catch(call_with_time_limit(5,
              forall(limit({MOST}, call_with_inference_limit(Q, 200000, R)),
                     ( R == inference_limit_exceeded -> write(limit), nl ; posplan_show(Vs) ))),
          E, fuzz_error(E)),
    write('---'), nl.
fuzz_error(time_limit_exceeded) :- !, write(limit), nl.
fuzz_error(error(resource_error(_), _)) :- !, write(limit), nl.
fuzz_error(error(occurs_check(_, _), _)) :- !, write(cyclic), nl.
fuzz_error(_) :- write(exception), nl.
fuzz_main :- forall(fuzz_query(Q, Vs), fuzz_report(Q, Vs)).
"""
)


def pure_terms(variables: list[str]):
    return st.sampled_from(variables or PURE) | nested(
        variables + PURE, "list", "cons", "g", most=3
    )


@st.composite
def pure_body(draw, variables: list[str]) -> str:
    """1-3 literals; arithmetic only on variables a `v/1` call has bound to an integer, and
    standard order only on those (two fresh variables have no fixed order).
    """
    body: list[str] = []
    numeric: list[str] = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(
            st.sampled_from(
                ["call", "call", "call", "v", "neg", "=", "\\=", "==", "\\==", "order", "arith"]
            )
        )
        var = draw(st.sampled_from(variables))
        if kind == "v":
            body.append(f"v({var})")
            numeric.append(var)
        elif kind == "arith" and numeric:
            a, b = draw(st.sampled_from(numeric)), draw(st.sampled_from([*numeric, "1", "2"]))
            if draw(st.booleans()):
                body.append(f"{a} {draw(st.sampled_from(ARITH_TESTS))} {b}")
            else:
                body.append(f"{var} is {a} {draw(st.sampled_from(['+', '-', '*']))} {b}")
        elif kind == "order" and numeric:
            op = draw(st.sampled_from(["@<", "@>=", "=="]))
            body.append(f"{draw(st.sampled_from(numeric))} {op} {draw(pure_terms([]))}")
        elif kind in ("call", "neg", "arith", "order"):
            name = draw(st.sampled_from(sorted(CALLABLE)))
            body.append(
                ("\\+ " if kind == "neg" else "")
                + draw(call(name, CALLABLE[name], pure_terms(variables)))
            )
        else:
            body.append(f"{var} {kind} {draw(pure_terms(variables))}")
    return ", ".join(body)


@st.composite
def pure_programs(draw) -> str:
    atoms = st.sampled_from(["a", "b", "c", "1", "2", "[]", "[a, b]"])
    lines = [LIBRARY]
    lines += [f"e({draw(atoms)}, {draw(atoms)})." for _ in range(draw(st.integers(1, 5)))]
    lines += [f"v({n})." for n in draw(st.lists(st.integers(0, 3), min_size=1, max_size=3))]
    for name, arity in (("r", 2), ("s", 1)):
        for _ in range(draw(st.integers(1, 3))):
            head = draw(call(name, arity, pure_terms(["A", "B", "C"])))
            body = draw(pure_body(["A", "B", "C"])) if draw(st.booleans()) else ""
            lines.append(head + (f" :- {body}" if body else "") + ".")
    return "\n".join(lines) + "\n"


@st.composite
def pure_goals(draw) -> str:
    names = draw(st.lists(st.sampled_from(sorted(CALLABLE)), min_size=1, max_size=2))
    args = st.sampled_from(["X", "Y", "Z", "_"]) | pure_terms(["X", "Y", "Z"])
    return ", ".join(draw(call(n, CALLABLE[n], args)) for n in names)


def swipl_runs(swipl: str, export: Path, goals: list[tuple[str, list[str]]]) -> list[list[str]]:
    """Each goal's answers from SWI-Prolog, then ``limit``, ``cyclic`` or ``exception`` if
    it was cut short.
    """
    driver = export.with_name("driver.pl")
    facts = "".join(f"fuzz_query(({goal}), [{', '.join(names)}]).\n" for goal, names in goals)
    driver.write_text(FUZZ_DRIVER + facts, encoding="utf-8")
    done = subprocess.run(
        [
            swipl,
            "--stack_limit=256m",
            "-q",
            "-g",
            "style_check(-singleton)",
            "-g",
            "set_prolog_flag(occurs_check, error)",
            "-g",
            f"consult('{export}'), consult('{driver}'), fuzz_main",
            "-t",
            "halt",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    blocks = done.stdout.split("---\n")
    assert len(blocks) == len(goals) + 1, done.stdout + done.stderr
    return [block.splitlines() for block in blocks[:-1]]


@settings(FUZZ, max_examples=25)
@given(program=pure_programs(), goals=st.lists(pure_goals(), min_size=1, max_size=4))
def test_random_pure_programs_answer_as_swipl_does(swipl, tmp_path_factory, capsys, program, goals):
    folder = tmp_path_factory.mktemp("swipl")
    path, export = folder / "pure.rules", folder / "pure.pl"
    path.write_text(program, encoding="utf-8")
    compiled = compile_rules([path])
    export.write_text(program_to_prolog(compiled), encoding="utf-8")
    named = [(g, [n for _, n in answer_names(compile_goal(compiled, g).clause)]) for g in goals]
    for goal, theirs in zip(goals, swipl_runs(swipl, export, named)):
        # A cyclic term: posplan has no occurs check and writes no cycles (tested apart).
        assume(theirs[-1:] != ["cyclic"])
        argv = [str(path), goal, "--json", "--max", str(MOST), *BUDGETS]
        code, out, err = query(capsys, argv)
        check_outcome(argv, code, out, err, True, MOST)
        mine = ["[" + ",".join(json.loads(row).values()) + "]" for row in out.splitlines()]
        ended = theirs.pop() if theirs[-1:] in (["limit"], ["exception"]) else None
        cut_short = (code == 2 and BUDGET_LINE.match(err)) or ended == "limit"
        context = f"{program}\n?- {goal}.\nposplan: {mine} {err}\nswipl: {theirs} {ended}"
        event("cut short" if cut_short else f"{min(len(mine), 3)}+ answers")
        if cut_short:  # the two stopped at different places: one is a prefix of the other
            n = min(len(mine), len(theirs))
            assert mine[:n] == theirs[:n], context
        else:
            assert mine == theirs and (code == 2) == (ended == "exception"), context


# --- (d) floats are written so that they read back ---------------------------------------


@settings(FUZZ, max_examples=60)
@given(x=st.floats(allow_nan=False, allow_infinity=False) | st.floats(1e15, 1e16))
def test_a_float_is_written_so_that_it_reads_back(fixed_program, capsys, x):
    code, out, err = query(capsys, [str(fixed_program), f"X = {x!r}"])
    assert (code, err) == (0, "") and out.startswith("X = ") and out.endswith("\n"), out
    written = float(out[4:])
    assert written == x and math.copysign(1, written) == math.copysign(1, x), out
