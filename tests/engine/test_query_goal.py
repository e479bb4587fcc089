"""A goal typed on the command line is parsed as one goal (paper §2.3: a query is a body of
literals) and compiled against the program's own names (DESIGN.md §5): nothing in it can
add an import or a declaration, and any predicate name the language reads can be queried.
"""

from __future__ import annotations

import pytest

import posplan.compiler.imports as imports
from posplan.cli.main import main
from posplan.compiler.compile import compile_text
from posplan.engine.engine import Engine
from posplan.engine.query import compile_goal
from posplan.errors import SourceError

pytestmark = pytest.mark.usefixtures("keep_recursion_limit")


def run(capsys, *argv):
    code = main(["query", *(str(a) for a in argv)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


@pytest.fixture
def reads(monkeypatch) -> list[str]:
    """Every rule file the compiler reads from here on."""
    seen: list[str] = []
    real = imports.read_source

    def spy(path):
        seen.append(str(path))
        return real(path)

    monkeypatch.setattr(imports, "read_source", spy)
    return seen


@pytest.mark.parametrize(
    ("tail", "where"),
    [
        ('\n.\nimport "{secret}"', "2:1"),
        ('. import "{secret}"', "1:5"),
        ("\n.\n:- dynamic p/1", "2:1"),
        ("\n.\nq(1).", "2:1"),
    ],
    ids=["import-on-its-own-line", "import-after-a-full-stop", "directive", "clause"],
)
def test_a_goal_cannot_smuggle_in_more_items(write, capsys, reads, tmp_path, tail, where):
    secret = tmp_path / "secret.rules"
    secret.write_text("this is not a rule file (\n", encoding="utf-8")
    rules = write("p.rules", "no prelude.\np(1).\n")
    code, out, err = run(capsys, rules, "true" + tail.format(secret=secret))
    assert (code, out) == (2, "")
    assert err.startswith(f"<goal>:{where}: error: a goal is one conjunction, ended by at most")
    assert "secret.rules" not in err.split("\n")[0]  # only the goal's own line shows it
    assert reads == [str(rules)]  # the rule file, and never the one the goal names


def test_the_issue_example_reads_no_file(write, capsys, reads):
    rules = write("p.rules", "no prelude.\np(1).\n")
    code, _, err = run(capsys, rules, 'true\n.\nimport "/etc/hostname"')
    assert code == 2 and err.startswith("<goal>:2:1: error: a goal is one conjunction")
    assert "hostname" not in err.split("\n")[0] and reads == [str(rules)]


def test_a_syntax_error_after_a_full_stop_points_into_the_goal(write, capsys):
    rules = write("p.rules", "no prelude.\np(1).\n")
    code, _, err = run(capsys, rules, "p(X). q(")
    assert code == 2 and err.startswith("<goal>:1:")


@pytest.mark.parametrize(
    ("fact", "goal", "answer"),
    [
        ("'é'(1).", "'é'(X)", "X = 1"),
        ("'<>'(2).", "'<>'(X)", "X = 2"),
        ("'½'(3).", "'½'(X)", "X = 3"),
        ("'ﬁ'(x).", "'ﬁ'(X)", "X = x"),
        ("'hello world'(5).", "'hello world'(X)", "X = 5"),
    ],
    ids=["e-acute", "angle-brackets", "one-half", "fi-ligature", "space"],
)
def test_any_predicate_name_can_be_queried(write, capsys, fact, goal, answer):
    rules = write("u.rules", f"no prelude.\n{fact}\n")
    assert run(capsys, rules, "true") == (0, "true\n", "")
    assert run(capsys, rules, goal) == (0, answer + "\n", "")


def test_a_ligature_name_with_many_first_arguments(write, capsys):
    """More first-argument keys than the engine inlines: a table of facts."""
    rules = write("fi.rules", "no prelude.\n" + "".join(f"'ﬁ'({i}).\n" for i in range(12)))
    assert run(capsys, rules, "'ﬁ'(7)") == (0, "true\n", "")
    code, out, _ = run(capsys, rules, "'ﬁ'(X)", "--max", "3")
    assert (code, out) == (0, "X = 0\nX = 1\nX = 2\n")


def test_a_goal_calls_names_the_program_declares_and_the_goal_cannot_declare():
    program = compile_text("no prelude.\n:- dynamic 'é'/1.\n'<>'(a) :- \\+ 'é'(a).\n")
    engine = Engine(program)
    assert list(engine.solve_text("'<>'(X), \\+ 'é'(X)")) == [{"X": "a"}]
    with pytest.raises(SourceError) as info:
        compile_goal(program, "dynamic(x)")
    (error,) = info.value.errors
    assert (error.path, error.line, error.column, error.code) == (
        "<goal>",
        1,
        1,
        "unknown-predicate",
    )


def test_goal_positions_are_the_goal_own(write, capsys):
    rules = write("p.rules", "no prelude.\np(1).\n")
    code, _, err = run(capsys, rules, "p(X),\n  q(X)")
    assert code == 2
    assert err.startswith("<goal>:2:3: error: unknown predicate `q/1`")
    assert "    2 |   q(X)" in err
