"""``posplan query`` against SWI-Prolog, solution for solution (issue: the Horn engine).

Every ``tests/data/prolog/*.rules`` program is exported as Prolog text by posplan, run in
``swipl`` query by query, and run through ``posplan query --json``; the two sequences of
solutions must be the same, in the same order, written the same way (SWI-Prolog writes with
``quoted(true), ignore_ops(true)``, unbound variables named ``_A``, ``_B``... as posplan does).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from posplan.cli.main import main
from posplan.compiler.compile import compile_rules
from posplan.compiler.prolog import program_to_prolog
from posplan.engine.answers import answer_names
from posplan.engine.query import compile_goal

DATA = Path(__file__).resolve().parents[1] / "data" / "prolog"
PROGRAMS = sorted(DATA.glob("*.rules"))

DRIVER = r""":- style_check(-singleton).
posplan_name(N, Name) :-
    L is 0'A + N mod 26, I is N // 26,
    ( I =:= 0 -> format(atom(Name), '_~c', [L]) ; format(atom(Name), '_~c~d', [L, I]) ).
posplan_bind([], _).
posplan_bind([V|Vs], N) :- posplan_name(N, Name), V = '$VAR'(Name), M is N + 1,
    posplan_bind(Vs, M).
posplan_show(Vs) :-
    copy_term(Vs, C), term_variables(C, Free), posplan_bind(Free, 0),
    write_term(C, [quoted(true), ignore_ops(true), numbervars(true)]), nl.
posplan_report(Q, Vs) :-
    catch(forall(Q, posplan_show(Vs)), _, (write(exception), nl)),
    write('---'), nl.
posplan_main :- forall(posplan_query(Q, Vs), posplan_report(Q, Vs)).
"""


def queries(path: Path) -> list[str]:
    return [
        line.split("query:", 1)[1].strip().rstrip(".")
        for line in path.read_text(encoding="utf-8").splitlines()
        if line.lstrip("% ").startswith("query:")
    ]


def swipl_answers(
    swipl: str, program: Path, goals: list[tuple[str, list[str]]], folder: Path
) -> list[list[str]]:
    """Each goal's solutions as SWI-Prolog prints them (``exception`` for an error)."""
    export = folder / f"{program.stem}.pl"
    export.write_text(program_to_prolog(compile_rules([program])), encoding="utf-8")
    driver = folder / f"driver_{program.stem}.pl"
    facts = "".join(f"posplan_query(({goal}), [{', '.join(names)}]).\n" for goal, names in goals)
    driver.write_text(DRIVER + facts, encoding="utf-8")
    done = subprocess.run(
        [
            swipl,
            "--stack_limit=512m",
            "-q",
            "-g",
            f"consult('{export}'), consult('{driver}'), posplan_main",
            "-t",
            "halt",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=folder,
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr
    blocks: list[list[str]] = [[]]
    for line in done.stdout.splitlines():
        if line == "---":
            blocks.append([])
        else:
            blocks[-1].append(line)
    return blocks[:-1]


def posplan_answers(program: Path, goal: str, capsys) -> list[str]:
    """The goal's solutions through ``posplan query --json``, as Prolog lists of values."""
    capsys.readouterr()
    status = main(["query", str(program), goal, "--json"])
    out = capsys.readouterr().out
    if status == 2:
        return ["exception"]
    answers = [json.loads(line) for line in out.splitlines()]
    assert status == (0 if answers else 1)
    return ["[" + ",".join(a.values()) + "]" for a in answers]


def test_the_corpus_is_big_enough():
    """The differential suite covers at least 30 programs with queries."""
    assert len([p for p in PROGRAMS if queries(p)]) >= 30


@pytest.mark.parametrize("program", PROGRAMS, ids=lambda p: p.stem)
def test_posplan_query_gives_swipl_solutions(program: Path, swipl: str, tmp_path: Path, capsys):
    compiled = compile_rules([program])
    goals = []
    for goal in queries(program):
        clause = compile_goal(compiled, goal).clause
        goals.append((goal, [name for _, name in answer_names(clause)]))
    assert goals, f"{program.name} names no queries"
    expected = swipl_answers(swipl, program, goals, tmp_path)
    assert len(expected) == len(goals)
    for (goal, _), want in zip(goals, expected):
        assert posplan_answers(program, goal, capsys) == want, goal
