"""The parser: every construct of the rule language parses to the AST written by hand.

AST equality ignores spans, so each group also checks a few spans (line and column) directly.
"""

from __future__ import annotations

import pytest
from helpers.ast_build import C, L, P, at, body, items, one, term

from posplan.dsl import ast
from posplan.dsl.ast import Atom as A
from posplan.dsl.ast import (
    Call,
    Clause,
    Comparison,
    MetaItem,
    Query,
)
from posplan.dsl.ast import Number as N
from posplan.dsl.ast import Var as V
from posplan.dsl.parser import parse_goal, parse_text
from posplan.errors import SourceError

# --- clauses -----------------------------------------------------------------------------


def test_fact():
    clause = one("parent(tom, bob).")
    assert clause == Clause(C("parent", A("tom"), A("bob")), (), "fact")
    assert at(clause) == (1, 1)
    assert clause.span.end_column == 18


def test_atom_fact():
    assert one("ready.") == Clause(A("ready"), (), "fact")


def test_prolog_rule():
    clause = one("anc(X, Y) :-\n    parent(X, Z),\n    anc(Z, Y).")
    assert clause == Clause(
        C("anc", V("X"), V("Y")),
        (Call(C("parent", V("X"), V("Z"))), Call(C("anc", V("Z"), V("Y")))),
        "prolog",
        arrow=":-",
    )
    assert at(clause.body[0]) == (2, 5)
    assert at(clause.body[1]) == (3, 5)
    assert at(clause.body[1].term.args[1]) == (3, 12)


@pytest.mark.parametrize("arrow", ["=>", "⇒"])
def test_paper_rule(arrow):
    clause = one(f"b1(X), b2 {arrow} h(X).")
    assert clause == Clause(
        C("h", V("X")), (Call(C("b1", V("X"))), Call(A("b2"))), "paper", arrow=arrow
    )
    # The span of a paper rule begins at its first condition; the head is after the arrow.
    assert at(clause) == (1, 1)
    assert at(clause.head) == (1, 14 - (arrow == "⇒"))


def test_named_rule_with_metadata():
    text = "rule reach_far [comfort = 2, tags = [bending, far]]:\n    p(X)\n    => q(X)."
    clause = one(text)
    assert clause == Clause(
        C("q", V("X")),
        (Call(C("p", V("X"))),),
        "rule",
        name="reach_far",
        meta=(
            MetaItem("comfort", N(2)),
            MetaItem("tags", L(A("bending"), A("far"))),
        ),
    )
    assert at(clause) == (1, 1)
    assert at(clause.meta[1]) == (1, 30)
    assert at(clause.head) == (3, 8)


def test_named_rule_without_metadata():
    clause = one("rule r: p => q.")
    assert clause == Clause(A("q"), (Call(A("p")),), "rule", name="r")


# --- body literals -----------------------------------------------------------------------


def test_queries_and_negations():
    lits = body("?g(X), ?not g(X), \\+ g(X), \\+ (a, b), not(g(X))")
    assert lits == (
        Query(C("g", V("X"))),
        Query(C("g", V("X")), negated=True),
        Query(C("g", V("X")), negated=True, prolog=True),
        Query(C(",", A("a"), A("b")), negated=True, prolog=True),
        Call(C("not", C("g", V("X")))),
    )
    assert [at(lit) for lit in lits] == [(1, 6), (1, 13), (1, 24), (1, 33), (1, 44)]


def test_negated_conjunction_keeps_comparisons_inside():
    (lit,) = body("\\+ (p(X), X > 3)")
    assert lit == Query(C(",", C("p", V("X")), C(">", V("X"), N(3))), negated=True, prolog=True)


@pytest.mark.parametrize(
    "op",
    ["=", "\\=", "==", "\\==", "<", "=<", ">", ">=", "=:=", "=\\=", "@<", "@>", "@=<", "@>=", "is"],
)
def test_every_comparison_operator(op):
    (lit,) = body(f"X {op} Y")
    assert lit == Comparison(op, V("X"), V("Y"))
    assert at(lit) == (1, 6)
    assert at(lit.right) == (1, 9 + len(op))


def test_temporal_ordering_with_arithmetic():
    (lit,) = body("T3 - T2 >= 0.5")
    assert lit == Comparison(">=", C("-", V("T3"), V("T2")), N(0.5))


# --- arithmetic --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a + b * c", C("+", A("a"), C("*", A("b"), A("c")))),
        ("(a + b) * c", C("*", C("+", A("a"), A("b")), A("c"))),
        ("a - b - c", C("-", C("-", A("a"), A("b")), A("c"))),
        ("a / b * c", C("*", C("/", A("a"), A("b")), A("c"))),
        ("7 mod 2 + 7 // 2", C("+", C("mod", N(7), N(2)), C("//", N(7), N(2)))),
        ("7 rem 2", C("rem", N(7), N(2))),
        ("2 ^ 3 ^ 2", C("^", N(2), C("^", N(3), N(2)))),
        ("- X", C("-", V("X"))),
        ("-X", C("-", V("X"))),
        ("-1", N(-1)),
        ("- 1", C("-", N(1))),
        ("3 - -1", C("-", N(3), N(-1))),
        ("-2.5", N(-2.5)),
        ("N-1", C("-", V("N"), N(1))),
        ("n - 1", C("-", A("n"), N(1))),
        ("1.5e3", N(1500.0)),
        ("2e-1", N(0.2)),
    ],
)
def test_arithmetic(text, expected):
    (lit,) = body(f"X is {text}")
    assert lit.right == expected


def test_power_operator_is_right_associative():
    (lit,) = body("X is 2 ** 3 ** 2")
    assert lit.right == C("**", N(2), C("**", N(3), N(2)))


def test_number_span_includes_its_sign():
    (lit,) = body("X = -1")
    assert at(lit.right) == (1, 10)
    assert lit.right.span.end_column == 12


# --- terms -------------------------------------------------------------------------------


def test_lists():
    assert term("[]") == A("[]")
    assert term("[a]") == L(A("a"))
    assert term("[a, B | T]") == L(A("a"), V("B"), tail=V("T"))
    assert term("[H | [b]]") == L(V("H"), tail=L(A("b")))
    assert at(term("[a, B | T]").tail) == (1, 11)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("Ag.Hand", P(V("Ag"), V("Hand"))),
        ("Ag.pelvis", P(V("Ag"), A("pelvis"))),
        ("agent.right_hand", P(A("agent"), A("right_hand"))),
        ("agent.Hand", P(A("agent"), V("Hand"))),
    ],
)
def test_part_paths(text, expected):
    node = term(text)
    assert node == expected
    assert at(node) == at(node.owner) == (1, 3)
    assert at(node.part) == (1, 3 + text.index(".") + 1)


def test_part_path_inside_compound_and_before_full_stop():
    clause = one("p(Ag.Hand) :- q(Ag.eyes).")
    assert clause.head == C("p", P(V("Ag"), V("Hand")))
    assert clause.body == (Call(C("q", P(V("Ag"), A("eyes")))),)


def test_hyphenated_atoms():
    assert term("within-view-of") == A("within-view-of")
    assert term("within-view-of(P, Ag.eyes)") == C("within-view-of", V("P"), P(V("Ag"), A("eyes")))


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("'hello world'", "hello world"),
        ("'it''s'", "it's"),
        ("'it\\'s'", "it's"),
        ("'a\\nb'", "a\nb"),
        ("'tab\\there'", "tab\there"),
        ("'back\\\\slash'", "back\\slash"),
        ("'Upper'", "Upper"),
        ("''", ""),
    ],
)
def test_quoted_atoms(text, name):
    assert term(text) == A(name)


def test_quoted_functor():
    assert term("'my pred'(a)") == C("my pred", A("a"))


def test_strings():
    assert term('"hello"') == ast.String("hello")
    assert term('"say \\"hi\\""') == ast.String('say "hi"')
    assert term('"line\\nbreak"') == ast.String("line\nbreak")
    assert term('"hello"') != A("hello")


def test_variables():
    assert term("X") == V("X")
    assert term("_") == V("_")
    assert term("_Ag") == V("_Ag")
    assert term("GoalPos2") == V("GoalPos2")


# --- layout ------------------------------------------------------------------------------


def test_comments_of_all_three_kinds():
    text = (
        "% a percent comment\n"
        "p(a). # a hash comment\n"
        "/* a block\n"
        "   comment */ q(b).\n"
        "r(c) :- /* inline */ p(c). % trailing\n"
        "s(X) :- X = 'not % a comment', Y = \"nor # this\", Y = Y.\n"
    )
    found = items(text)
    assert [i.head for i in found[:3]] == [C("p", A("a")), C("q", A("b")), C("r", A("c"))]
    assert found[2].body == (Call(C("p", A("c"))),)
    assert found[3].body[0].right == A("not % a comment")
    assert found[3].body[1].right == ast.String("nor # this")
    assert at(found[1]) == (4, 15)
    assert at(found[2].body[0]) == (5, 22)


def test_full_stop_before_comment_and_at_end_of_file():
    assert len(items("p(a).% c\nq(b).#c\nr(c).")) == 3


def test_empty_file():
    assert parse_text("", "empty.rules") == ast.RuleFile("empty.rules", ())
    assert parse_text("% only a comment\n").items == ()


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("foo(is).", Clause(C("foo", A("is")), (), "fact")),
        ("answer(no).", Clause(C("answer", A("no")), (), "fact")),
        ("rule(x).", Clause(C("rule", A("x")), (), "fact")),
        ("import.", Clause(A("import"), (), "fact")),
        ("no.", Clause(A("no"), (), "fact")),
        (
            "p(not, if, and, mod).",
            Clause(C("p", A("not"), A("if"), A("and"), A("mod")), (), "fact"),
        ),
        ("is(a) :- rule.", Clause(C("is", A("a")), (Call(A("rule")),), "prolog", arrow=":-")),
        (
            "p :- X = part.",
            Clause(A("p"), (Comparison("=", V("X"), A("part")),), "prolog", arrow=":-"),
        ),
    ],
)
def test_keywords_are_ordinary_atoms(text, expected):
    assert one(text) == expected


def test_rule_file_keeps_path_and_order():
    parsed = parse_text("a. b. c.", "mine.rules")
    assert parsed.path == "mine.rules"
    assert [i.head for i in parsed.items] == [A("a"), A("b"), A("c")]
    assert [at(i) for i in parsed.items] == [(1, 1), (1, 4), (1, 7)]


# --- parse_goal --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text", ["pick-up(agent, block)", "pick-up(agent, block).", "  pick-up(agent, block) . "]
)
def test_parse_goal(text):
    assert parse_goal(text) == C("pick-up", A("agent"), A("block"))


def test_parse_goal_with_variables_and_paths():
    assert parse_goal("reach(Ag.right_hand, X)") == C("reach", P(V("Ag"), A("right_hand")), V("X"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a :- b", "not a rule"),
        ("a. b.", "one term"),
        ("X = a", "a fact must be"),
    ],
)
def test_parse_goal_refuses_more_than_one_term(text, message):
    with pytest.raises(SourceError) as info:
        parse_goal(text)
    (diag,) = info.value.diagnostics
    assert message in diag.message
    assert diag.path == "<goal>"
    assert (diag.line, diag.column) == (1, 1)


def test_parse_goal_reports_syntax_errors_with_position():
    with pytest.raises(SourceError) as info:
        parse_goal("reach(a, b")
    (diag,) = info.value.diagnostics
    assert diag.code == "unclosed-bracket"
    assert (diag.line, diag.column) == (1, 6)


def test_compound_and_list_spans_include_the_closing_bracket():
    node = term("f(a, b)")
    assert (node.span.end_line, node.span.end_column) == (1, 10)
    lst = term("[a, b]")
    assert (lst.span.end_line, lst.span.end_column) == (1, 9)


def test_doubled_quote_only_inside_quoted_atoms():
    (atom, string) = term("f('it''s', \"it''s\")").args
    assert atom == A("it's")
    assert string == ast.String("it''s")


def test_unknown_escape_is_an_error_with_its_place():
    with pytest.raises(SourceError) as info:
        parse_text("p(x).\nq('a\\qb').\n", "t.rules")
    (diag,) = info.value.diagnostics
    assert diag.code == "bad-escape"
    assert "`\\q`" in diag.message
    assert (diag.line, diag.column) == (2, 3)


@pytest.mark.parametrize(
    ("text", "message", "column"),
    [
        ("p(" + "1" * 5000 + ").", "this integer has 5000 digits", 3),
        ("p(X) :- X = 1e999.", "`1e999` is too large for a floating-point number", 13),
    ],
)
def test_numbers_out_of_range_are_diagnostics(text, message, column):
    with pytest.raises(SourceError) as info:
        parse_text(text, "t.rules")
    (diag,) = info.value.diagnostics
    assert diag.code == "bad-number"
    assert message in diag.message
    assert (diag.line, diag.column) == (1, column)


def test_mod_and_rem_are_operators_only_where_one_may_stand():
    clause = one("a mod X.")
    assert clause.head == C("mod", A("a"), V("X"))
    (cmp,) = body("Y is X mod 2 rem 3")
    assert cmp.right == C("rem", C("mod", V("X"), N(2)), N(3))
    assert term("mod") == A("mod")


def test_comparisons_may_be_arguments():
    (call,) = body("not(X = 2)")
    assert call == Call(C("not", C("=", V("X"), N(2))))
    assert term("[A == B, C is 1]") == L(C("==", V("A"), V("B")), C("is", V("C"), N(1)))


def test_a_block_comment_may_follow_the_full_stop():
    assert items("p./* c */ q.\nr.") == (
        Clause(A("p"), (), "fact"),
        Clause(A("q"), (), "fact"),
        Clause(A("r"), (), "fact"),
    )
