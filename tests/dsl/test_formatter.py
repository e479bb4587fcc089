"""``posplan fmt``: canonical layout, operators, quoting, comments, and the command line."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from posplan.cli.main import main
from posplan.dsl.formatter import WIDTH, format_source
from posplan.dsl.parser import parse_text
from posplan.dsl.source import Source

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "paper_rules" / "paper.rules"
PRELUDE = ROOT / "posplan" / "stdlib_rules" / "prelude.rules"
PROLOG = sorted((ROOT / "tests" / "data" / "prolog").glob("*.rules"))


def fmt(text: str) -> str:
    return format_source(Source("t.rules", text))


def comments(text: str) -> list[str]:
    return re.findall(r"[#%][^\n]*", text)


# --- whole files -------------------------------------------------------------------------


@pytest.mark.parametrize("path", [PAPER, PRELUDE, *PROLOG], ids=lambda p: p.name)
def test_file_formats_to_the_same_tree_keeping_comments(path: Path) -> None:
    text = path.read_text("utf-8")
    out = fmt(text)
    assert fmt(out) == out
    assert parse_text(out, "t.rules").items == parse_text(text, "t.rules").items
    assert comments(out) == comments(text)
    too_long = [line for line in out.split("\n") if len(line) > WIDTH]
    assert too_long == []


def test_paper_rules_keep_their_layout_and_blank_lines() -> None:
    out = fmt(PAPER.read_text("utf-8"))
    lines = out.split("\n")
    # The blank line between the header and the comment on Rule 1 is kept.
    assert lines[1].startswith("# They compile as they stand")
    assert lines[2] == ""
    assert lines[3] == "# Rule 1 (paper Table 3)"
    assert lines[4] == "rule reach_far:"
    # The long literal of Rule 1 breaks its arguments, aligned after their brackets.
    assert lines[9:12] == [
        "    achieve(Ag, maximum(parallel(forward-axis-of(Ag.pelvis),",
        " " * 33 + "direction-of(ground-of(Ag.pelvis), ground-of(GoalPos)))),",
        " " * 12 + "[T1, T2]),",
    ]
    assert lines[14] == "    => achieve(Ag, positioned-at(Ag.Hand, GoalPos), [T1, T3])."
    assert lines[15] == ""
    assert lines[16] == "# Rule 2 (paper Table 4)"


def test_prelude_is_canonical_but_for_one_deduction() -> None:
    text = PRELUDE.read_text("utf-8")
    out = fmt(text)
    # Declarations keep their metadata on a line of its own, as written.
    assert "relation within-view-of(Position: position, Viewer: part)\n    [doc = " in out
    assert "primitive move(Ag: agent, Pivot: pivot, Part: part, Goal: position)\n" in out
    assert "    [duration = 1.0, part = Part, pivot = Pivot]:\n" in out
    # Only the deduction's two literals, written on one line, go to a line each.
    expected = text.replace(
        "    holding(_Ag, Hand, Obj), positioned-at(Hand, Position)\n",
        "    holding(_Ag, Hand, Obj),\n    positioned-at(Hand, Position)\n",
    )
    assert out == expected


# --- layouts -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("parent( tom,bob ) .", "parent(tom, bob)."),
        ("p(X):-q(X),\n   r(X).", "p(X) :- q(X), r(X)."),
        ("a,b=>c.", "a, b => c."),
        ("a, b ⇒ c.", "a, b ⇒ c."),
        (":- dynamic p/1,q/2.", ":- dynamic p/1, q/2."),
        (":- dynamic(p/1).", ":- dynamic p/1."),
        (":-  initialization(main).", ":- initialization(main)."),
        ("no   prelude.", "no prelude."),
        ('import "x.rules".', 'import "x.rules".'),
        ("part  pelvis[pivot=toes].", "part pelvis [pivot = toes]."),
        (
            "primitive grasp(Ag: agent, H: part) [duration = 0.5]: initiates holding(Ag, H).",
            "primitive grasp(Ag: agent, H: part) [duration = 0.5]: initiates holding(Ag, H).",
        ),
        ("rule r[comfort=2]: a => b.", "rule r [comfort = 2]: a => b."),
        ("p :- X = [a,b|T], Y = [].", "p :- X = [a, b | T], Y = []."),
    ],
)
def test_short_items_stay_on_one_line(source: str, expected: str) -> None:
    assert fmt(source) == expected + "\n"


def test_long_prolog_rule_puts_one_literal_a_line() -> None:
    body = ", ".join(f"condition_number_{i}(Argument{i})" for i in range(4))
    out = fmt(f"head(X) :- {body}.")
    assert out == (
        "head(X) :-\n"
        "    condition_number_0(Argument0),\n"
        "    condition_number_1(Argument1),\n"
        "    condition_number_2(Argument2),\n"
        "    condition_number_3(Argument3).\n"
    )


def test_long_paper_rule_keeps_its_first_literal_at_column_zero() -> None:
    text = (
        "holdat(a_long_condition(X), T1), achieve(Ag, another_long_goal(X, Y), [T1, T2]) "
        "=> reached_the_goal(X, Y)."
    )
    assert fmt(text) == (
        "holdat(a_long_condition(X), T1),\n"
        "    achieve(Ag, another_long_goal(X, Y), [T1, T2])\n"
        "    => reached_the_goal(X, Y).\n"
    )


def test_declaration_with_a_body_breaks_after_its_opening() -> None:
    text = (
        "primitive lift(Ag: agent, Hand: part, Obj: object) [duration = 0.8, part = Hand]: "
        "initiates lifted(Obj) if ?holding(Ag, Hand, Obj) and free(Hand), terminates on(Obj)."
    )
    assert fmt(text) == (
        "primitive lift(Ag: agent, Hand: part, Obj: object) [duration = 0.8, part = Hand]:\n"
        "    initiates lifted(Obj) if ?holding(Ag, Hand, Obj) and free(Hand),\n"
        "    terminates on(Obj).\n"
    )


def test_long_metadata_moves_to_its_own_line() -> None:
    doc = "x" * 60
    out = fmt(f'relation near(Position: position, Part: part) [doc = "{doc}"].')
    assert out == f'relation near(Position: position, Part: part)\n    [doc = "{doc}"].\n'


def test_only_a_token_longer_than_the_width_overflows() -> None:
    doc = "y" * 120
    out = fmt(f'p(a, "{doc}", b).')
    assert out == f'p(a, "{doc}",\n  b).\n'


def test_a_far_right_bracket_hangs_its_arguments() -> None:
    args = ", ".join(f"argument_{i}" for i in range(6))
    text = f"p :- X = outer_functor_name(inner_functor_name(deeper_functor_name({args})))."
    out = fmt(text)
    assert out.split("\n")[:2] == [
        "p :-",
        "    X = outer_functor_name(inner_functor_name(deeper_functor_name(argument_0, argument_1,",
    ]
    assert all(len(line) <= WIDTH for line in out.split("\n"))
    assert parse_text(out).items == parse_text(text).items


# --- operators ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("X = - 1", "X = - 1"),  # the term -(1)
        ("X = -1", "X = -1"),  # the number
        ("X = -(1)", "X = - 1"),
        ("X = - -1", "X = - -1"),
        ("X = -(-(a))", "X = - -a"),
        ("X = a - (b - c)", "X = a - (b - c)"),
        ("X = (a - b) - c", "X = a - b - c"),
        ("X = A-B-C", "X = A - B - C"),
        ("X = a-b-c", "X = a-b-c"),  # one atom: a hyphen before a letter joins words
        ("X = N-1", "X = N - 1"),
        ("X = a * (b + c)", "X = a * (b + c)"),
        ("X = (a + b) * c", "X = (a + b) * c"),
        ("X = a + b * c", "X = a + b * c"),
        ("X = a / (b * c)", "X = a / (b * c)"),
        ("X = a mod (b // c)", "X = a mod (b // c)"),
        ("X = 2 ** (3 ** 2)", "X = 2 ** 3 ** 2"),  # right-associative
        ("X = (2 ** 3) ** 2", "X = (2 ** 3) ** 2"),
        ("X = 2**3", "X = 2 ** 3"),
        ("X = 2 ^ (3 ^ 2)", "X = 2 ^ 3 ^ 2"),
        ("X = (2 ^ 3) ^ 2", "X = (2 ^ 3) ^ 2"),
        ("X = -a ^ 2", "X = -a ^ 2"),
        ("X = -(a ^ 2)", "X = -(a ^ 2)"),
        ("X = -(a + b)", "X = -(a + b)"),
        ("X = +a", "X = +a"),
        ("X = 1 - -1", "X = 1 - -1"),
        ("X = (a = b)", "X = (a = b)"),
        ("X = (a, b, c)", "X = (a, b, c)"),
        ("X = ((a, b), c)", "X = ((a, b), c)"),
        ("\\+ X = Y", "\\+ X = Y"),
        ("\\+ (X = Y)", "\\+ X = Y"),
        ("\\+ (a, b)", "\\+ (a, b)"),
        ("\\+ (X = Y, b)", "\\+ (X = Y, b)"),
        ("\\+member(X, L)", "\\+ member(X, L)"),
        ("?not  holdat(F, T)", "?not holdat(F, T)"),
        ("(a = b) = c", "(a = b) = c"),
        ("T3-T2>=0.5", "T3 - T2 >= 0.5"),
        ("N1 is N-1", "N1 is N - 1"),
        ("X = f('-'(a, b, c))", "X = f('-'(a, b, c))"),
        ("X = '-'(Y: t)", "X = '-'(Y: t)"),
    ],
)
def test_operators_are_bracketed_only_where_needed(source: str, expected: str) -> None:
    out = fmt(f"p :- {source}.")
    assert out == f"p :- {expected}.\n"
    assert parse_text(out).items == parse_text(f"p :- {source}.").items


def test_a_head_beginning_with_an_atom_and_mod_is_bracketed() -> None:
    # After a word, the lexer would read `mod` as an atom (`part pelvis`); brackets avoid it.
    source = "'mod'(a, X). p :- a mod X = 1."
    out = fmt(source)
    assert out == "(a mod X).\np :- (a mod X) = 1.\n"
    assert parse_text(out).items == parse_text(source).items


# --- quoting -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("p('hello world').", "p('hello world')."),
        ("p([]).", "p([])."),
        ("p('[]').", "p([])."),
        ("'[]'(a).", "'[]'(a)."),
        ("p('abc').", "p(abc)."),
        ("p(within-view-of).", "p(within-view-of)."),
        ("p('within-view-of').", "p(within-view-of)."),
        ("p('a-B', 'a-').", "p('a-B', 'a-')."),
        ("p('Abc', '_x', '1').", "p('Abc', '_x', '1')."),
        ("p('it''s').", "p('it\\'s')."),
        ("p('a\\nb').", "p('a\\nb')."),
        ('p("say \\"hi\\"").', 'p("say \\"hi\\"").'),
        ("p('not', 'is', 'mod').", "p('not', 'is', 'mod')."),
        ("not(X).", "not(X)."),
        ("'hello world'(X).", "'hello world'(X)."),
        ("p(Ag.right_hand, agent.eyes).", "p(Ag.right_hand, agent.eyes)."),
    ],
)
def test_atoms_are_quoted_only_where_they_must_be(source: str, expected: str) -> None:
    out = fmt(source)
    assert out == expected + "\n"
    assert parse_text(out).items == parse_text(source).items


# --- comments and blank lines ------------------------------------------------------------


def test_blank_lines_are_kept_and_collapsed_to_one() -> None:
    source = "% header\n\n\n\n% about p\np(a).\n\n\n\nq(b).\nr(c).\n\n% end\n"
    assert fmt(source) == "% header\n\n% about p\np(a).\n\nq(b).\nr(c).\n\n% end\n"


def test_comments_after_a_full_stop_stay_on_its_line() -> None:
    source = "p(a).   % the first\nq(b). /* block */ r(c).\n"
    assert fmt(source) == "p(a).  % the first\nq(b).  /* block */\nr(c).\n"


def test_comments_inside_a_clause_move_before_it() -> None:
    source = "p(X) :- % why\n    q(X), /* and */\n    r(X).\n"
    out = fmt(source)
    assert out == "% why\n/* and */\np(X) :- q(X), r(X).\n"
    assert fmt(out) == out


def test_an_empty_file_stays_empty_and_a_comment_only_file_keeps_it() -> None:
    assert fmt("") == ""
    assert fmt("\n\n") == ""
    assert fmt("# only\n\n\n# this\n") == "# only\n\n# this\n"


# --- the command line --------------------------------------------------------------------

UGLY = "p( a ) .\nq(X):-p(X).\n"
PRETTY = "p(a).\nq(X) :- p(X).\n"


def test_fmt_prints_the_formatted_file(tmp_path: Path, capsys) -> None:
    path = tmp_path / "u.rules"
    path.write_text(UGLY, "utf-8")
    assert main(["fmt", str(path)]) == 0
    assert capsys.readouterr().out == PRETTY
    assert path.read_text("utf-8") == UGLY


def test_fmt_check_exits_1_on_an_unformatted_file_and_0_on_a_formatted_one(
    tmp_path: Path, capsys
) -> None:
    ugly, pretty = tmp_path / "u.rules", tmp_path / "p.rules"
    ugly.write_text(UGLY, "utf-8")
    pretty.write_text(PRETTY, "utf-8")
    assert main(["fmt", "--check", str(ugly)]) == 1
    assert f"{ugly}: would be reformatted" in capsys.readouterr().err
    assert main(["fmt", "--check", str(pretty)]) == 0
    assert ugly.read_text("utf-8") == UGLY


def test_fmt_write_rewrites_the_file(tmp_path: Path) -> None:
    path = tmp_path / "u.rules"
    path.write_text(UGLY, "utf-8")
    assert main(["fmt", "--write", str(path)]) == 0
    assert path.read_text("utf-8") == PRETTY
    assert main(["fmt", "--check", str(path)]) == 0


def test_fmt_on_a_syntax_error_exits_2_and_leaves_the_file(tmp_path: Path, capsys) -> None:
    path = tmp_path / "bad.rules"
    text = "p(a).\nq(X :- p(X).\n"
    path.write_text(text, "utf-8")
    assert main(["fmt", "--write", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:2:")
    assert ": error: " in err
    assert path.read_text("utf-8") == text
    assert [p.name for p in tmp_path.iterdir()] == ["bad.rules"]  # no temporary file left
