"""The pure Horn part of a program as Prolog (DESIGN.md §5), checked against SWI-Prolog.

Each ``tests/data/prolog/*.rules`` file is plain Prolog as well as posplan. It names its
queries in ``% query: Goal`` lines (an ``% expect: N`` line after one says how many answers it
has). SWI-Prolog runs the queries once on the original file and once on posplan's export, and
the two outputs must be the same text: same answers, same order, same printing.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from posplan.cli.main import main
from posplan.compiler.compile import compile_rules, compile_text
from posplan.compiler.prolog import program_to_prolog, pure_predicates
from posplan.compiler.writer import prolog_atom

DATA = Path(__file__).resolve().parents[1] / "data" / "prolog"
PROGRAMS = sorted(DATA.glob("*.rules"))
PAPER = Path(__file__).resolve().parents[2] / "examples" / "paper_rules" / "paper.rules"

# Prints each query's answers as the list of its variables, one answer a line, then `---`;
# an exception is printed too, so that it shows in the comparison instead of vanishing.
DRIVER = r""":- style_check(-singleton).
posplan_report(Q) :-
    term_variables(Q, Vs),
    catch(forall(Q, (numbervars(Vs, 0, _), writeq(Vs), nl)), E,
          (print_message(error, E), writeq(exception(E)), nl)),
    write('---'), nl.
posplan_main :- forall(posplan_query(Q), posplan_report(Q)).
"""


@pytest.fixture(autouse=True)
def _no_cache(monkeypatch):
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")


def queries(path: Path) -> list[tuple[str, int | None]]:
    """The ``% query:`` lines of a data file, each with its ``% expect:`` count if any."""
    out: list[tuple[str, int | None]] = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if m := re.match(r"%\s*query:\s*(.+?)\.?\s*$", line):
            out.append((m.group(1), None))
        elif m := re.match(r"%\s*expect:\s*(\d+)\s*$", line):
            out[-1] = (out[-1][0], int(m.group(1)))
    return out


def run_swipl(swipl: str, program: Path, goals: list[str], folder: Path) -> str:
    driver = folder / f"driver_{program.stem}.pl"
    facts = "".join(f"posplan_query(({goal})).\n" for goal in goals)
    driver.write_text(DRIVER + facts, encoding="utf-8")
    goal = f"consult('{program}'), consult('{driver}'), posplan_main"
    done = subprocess.run(
        [swipl, "--stack_limit=256m", "-q", "-g", goal, "-t", "halt"],
        capture_output=True,
        text=True,
        timeout=30,
        cwd=folder,
    )
    # A syntax error or warning while loading either file is a failure of its own.
    assert done.stderr == "", f"{program.name}:\n{done.stderr}"
    assert done.returncode == 0, done.stdout
    return done.stdout


def answers(output: str) -> list[list[str]]:
    blocks = output.split("---\n")
    assert blocks[-1] == ""
    return [block.splitlines() for block in blocks[:-1]]


def test_there_are_enough_programs():
    assert len(PROGRAMS) >= 12
    assert all(queries(p) for p in PROGRAMS), "every data file names a query"


@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.stem)
def test_export_answers_like_the_original(path, swipl, tmp_path):
    program = compile_rules([path], use_cache=False)
    exported = program_to_prolog(program)
    # The data files are pure Horn clauses, so all of them is exported.
    assert len(re.findall(r"\.$", exported, flags=re.M)) >= len(program.clauses)
    original = tmp_path / "original.pl"
    original.write_text(path.read_text(encoding="utf-8"), encoding="utf-8")
    export = tmp_path / "export.pl"
    export.write_text(exported, encoding="utf-8")
    goals = queries(path)
    expected = run_swipl(swipl, original, [g for g, _ in goals], tmp_path)
    assert "exception(" not in expected
    got = run_swipl(swipl, export, [g for g, _ in goals], tmp_path)
    assert got == expected
    per_query = answers(expected)
    assert len(per_query) == len(goals)
    for (goal, count), lines in zip(goals, per_query):
        if count is not None:
            assert len(lines) == count, f"{goal}: {lines}"
    if path.stem != "fails":
        assert any(per_query), f"{path.name}: the queries should have answers"


def test_six_queens_has_four_solutions(swipl, tmp_path):
    export = tmp_path / "queens.pl"
    export.write_text(program_to_prolog(compile_rules([DATA / "queens.rules"], use_cache=False)))
    [lines] = answers(run_swipl(swipl, export, ["queens(6, Qs)"], tmp_path))
    assert lines == [
        "[[2,4,6,1,3,5]]",
        "[[3,6,2,5,1,4]]",
        "[[4,1,5,2,6,3]]",
        "[[5,3,1,6,4,2]]",
    ]


def test_naive_reverse_of_thirty(swipl, tmp_path):
    export = tmp_path / "nrev.pl"
    export.write_text(program_to_prolog(compile_rules([DATA / "nrev.rules"], use_cache=False)))
    [lines] = answers(run_swipl(swipl, export, ["range(1, 30, L), nrev(L, R)"], tmp_path))
    [line] = lines
    backwards = ",".join(str(i) for i in range(30, 0, -1))
    assert line.endswith(f",[{backwards}]]")


# --- what is exported, and how ----------------------------------------------------------


MIXED = """
n(1).
n(2).
seen(P) :- ?within-view-of(P, me.eyes).
uses_seen(P) :- seen(P), n(1).
twice(X, Y) :- n(X), Y is X * 2.
"""


def test_impure_clauses_are_left_out(swipl, tmp_path):
    program = compile_rules([PAPER], texts=[("mixed.rules", MIXED)], use_cache=False)
    assert pure_predicates(program) == {"n/1", "twice/2"}
    text = program_to_prolog(program)
    assert text.startswith("% The pure Horn part of a posplan program.\n")
    assert "n(1).\nn(2).\n" in text
    assert "twice(X,Y) :-\n    n(X),\n    is(Y,'*'(X,2))." in text
    # World queries, paper rules, and whatever calls them do not appear.
    for absent in ("seen", "achieve", "holdat", "within", "$part"):
        assert absent not in text
    export = tmp_path / "mixed.pl"
    export.write_text(text)
    [lines] = answers(run_swipl(swipl, export, ["twice(X, Y)"], tmp_path))
    assert lines == ["[1,2]", "[2,4]"]


def test_paper_rules_export_nothing():
    program = compile_rules([PAPER], use_cache=False)
    assert program_to_prolog(program) == "% The pure Horn part of a posplan program.\n"


def test_export_follows_comfort_order():
    program = compile_text(
        "no prelude.\n"
        "rule b [comfort = 2]: true => pick(b).\n"
        "rule a [comfort = 1]: true => pick(a).\n"
        "pick(c).\n",
        use_cache=False,
    )
    text = program_to_prolog(program)
    assert text.index("pick(c).") < text.index("pick(a) :-") < text.index("pick(b) :-")


def test_dynamic_and_auxiliary_clauses():
    program = compile_text(
        "no prelude.\n:- dynamic seen/1.\nok(X) :- n(X), \\+ (seen(X), n(X)).\nn(1).\n",
        use_cache=False,
    )
    text = program_to_prolog(program)
    assert ":- dynamic(seen/1).\n" in text
    assert "ok(X) :-\n    n(X),\n    \\+ '$neg1'(X)." in text
    assert "'$neg1'(X) :-\n    seen(X),\n    n(X)." in text


@pytest.mark.parametrize(
    ("atom", "text"),
    [
        ("plain", "plain"),
        ("camelCase_1", "camelCase_1"),
        ("[]", "[]"),
        ("Upper", "'Upper'"),
        ("hello world", "'hello world'"),
        ("it's", "'it\\'s'"),
        ("a\\b", "'a\\\\b'"),
        ("", "''"),
        ("within-view-of", "'within-view-of'"),
        ("$neg1", "'$neg1'"),
        ("é", "'é'"),
        ("line\nbreak", "'line\\nbreak'"),
    ],
)
def test_the_export_quotes_every_atom_but_the_plain_words(atom, text):
    assert prolog_atom(atom, portable=True) == text


def test_cli_prolog_output_is_the_same_text(tmp_path, capsys):
    source = DATA / "family.rules"
    out_json, out_pl = tmp_path / "family.json", tmp_path / "family.pl"
    code = main(["compile", str(source), "-o", str(out_json), "--prolog", str(out_pl)])
    assert code == 0
    assert out_pl.read_text(encoding="utf-8") == program_to_prolog(
        compile_rules([source], use_cache=False)
    )
    assert f"wrote {out_json}" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("text", "goal"),
    [
        pytest.param(
            "power(X) :- X is 2 ** 3.\n",
            "power(X)",
            id="power",
        ),
    ],
)
def test_known_differences(text, goal, swipl, tmp_path):
    original = tmp_path / "original.pl"
    original.write_text(text, encoding="utf-8")
    export = tmp_path / "export.pl"
    export.write_text(
        program_to_prolog(compile_rules([original], use_cache=False)), encoding="utf-8"
    )
    expected = run_swipl(swipl, original, [goal], tmp_path)
    assert run_swipl(swipl, export, [goal], tmp_path) == expected


def test_quoted_nil_is_the_empty_list():
    # posplan reads '[]' as [] (traditional and ISO Prolog); SWI-Prolog 7 keeps them apart,
    # so a program relying on that difference is exported with it lost (docs/language.md).
    program = compile_rules(
        texts=[("nil.rules", "no prelude.\nnil('[]').\nnil([]).\n")], use_cache=False
    )
    assert [c.head.args[0] for c in program.clauses] == ["[]", "[]"]
    assert "nil([])." in program_to_prolog(program)


def test_a_dynamic_predicate_with_impure_clauses_keeps_its_callers_out():
    text = (
        ":- dynamic q/1.\n"
        "q(X) :- ?within-view-of(X, agent.eyes).\n"
        "q(2).\n"
        "p(X) :- q(X).\n"
        "r(X) :- visited(X).\n"
        ":- dynamic visited/1.\n"
    )
    exported = program_to_prolog(compile_rules(texts=[("t.rules", text)], use_cache=False))
    assert "p(" not in exported  # p calls the world through q: not pure Horn
    assert "r(X) :-" in exported  # visited/1 is dynamic with no clauses: empty, as in Prolog
