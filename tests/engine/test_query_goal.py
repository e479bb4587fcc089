"""A goal typed on the command line is parsed as one goal (paper §2.3: a query is a body of
literals) and compiled against the program's own names (DESIGN.md §5): nothing in it can
add an import or a declaration, and any predicate name the language reads can be queried.
"""

from __future__ import annotations

import json

import pytest

import posplan.compiler.imports as imports
from posplan.cli.main import main
from posplan.compiler.compile import compile_text
from posplan.compiler.json_io import program_from_json, program_to_json
from posplan.compiler.terms import Struct, Var
from posplan.dsl import spelling
from posplan.engine import query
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


def renamed(program_json: dict, old: str, new: str) -> dict:
    """A program's JSON with the predicate ``old`` called ``new`` everywhere (keys, heads,
    calls): a program no rule file wrote, as another tool may hand one over.
    """
    text = json.dumps(program_json).replace(f'"{old}', '"' + json.dumps(new)[1:-1])
    return json.loads(text)


# NUL, a carriage return (which reading a file turns into a line break), a line separator,
# quotes, a backslash and a keyword: if the goal were compiled by writing the program's
# predicates back into rule text, one slip of that writer and this program could not be
# queried at all.
ODD_NAME = "\x00 not\r\n'\"\\\u2028"


def test_a_program_from_json_with_a_name_no_rule_file_holds_as_is_is_queried(monkeypatch):
    parsed: list[str] = []
    real = query.parse_source
    monkeypatch.setattr(query, "parse_source", lambda s: parsed.append(s.text) or real(s))
    compiled = compile_text("no prelude.\nask(X) :- callee(X), \\+ callee(2).\ncallee(1).\n")
    program = program_from_json(renamed(program_to_json(compiled), "callee", ODD_NAME))
    assert f"{ODD_NAME}/1" in program.index
    engine = Engine(program)
    assert list(engine.solve_text("ask(X)")) == [{"X": "1"}]
    clause = compile_goal(program, "ask(X)").clause
    assert [lit.term for lit in clause.body] == [Struct("ask", (Var(0),))]
    # the only text read is the goal's own: no predicate of the program was written out
    assert parsed and all("ask(X)" in text and "not" not in text for text in parsed)


def test_a_program_from_json_is_queried_by_a_name_only_quotes_can_spell():
    name = "é\n'\"\\ not"
    compiled = compile_text("no prelude.\ncallee(1).\ncallee(2).\n")
    program = program_from_json(renamed(program_to_json(compiled), "callee", name))
    goal = f"{spelling.atom_text(name, functor=True)}(X), X > 1"
    assert list(Engine(program).solve_text(goal)) == [{"X": "2"}]
