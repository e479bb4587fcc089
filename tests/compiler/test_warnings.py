"""The compiler's warnings (DESIGN.md §4): singleton variables, time variables unrelated to
the head's interval, swapped arguments (the paper's Rule 2), misspelt function names.
"""

from __future__ import annotations

from pathlib import Path

from helpers.rendering import assert_renders

from posplan.compiler.compile import check_rules
from posplan.compiler.terms import Struct, Var

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "examples" / "paper_rules" / "paper.rules"


# --- warnings ----------------------------------------------------------------------------


def test_singleton_warnings_with_positions(broken_dir):
    path = broken_dir / "warn_singleton.rules"
    result = check_rules([path], use_cache=False)
    assert result.program is not None
    assert [(d.code, d.line, d.column) for d in result.warnings] == [
        ("singleton", 2, 7),
        ("singleton", 2, 26),
    ]
    first = result.warnings[0]
    assert first.severity == "warning"
    assert "singleton variable `X`" in first.message
    assert first.hint == "if that is intended, call it `_X`"
    assert_renders(first, path)


def test_underscore_variables_are_not_singletons():
    result = check_rules(texts=[("m.rules", "q(a).\np(_X, _) :- q(_Y).\n")], use_cache=False)
    assert result.program is not None
    assert result.diagnostics == ()


def test_unrelated_time_variables(broken_dir):
    path = broken_dir / "warn_unrelated_time.rules"
    result = check_rules([path], use_cache=False)
    assert result.program is not None
    assert [(d.code, d.line, d.column) for d in result.warnings] == [
        ("unrelated-time", 3, 53),
        ("unrelated-time", 3, 57),
    ]
    first = result.warnings[0]
    assert "time variable `T5` is not related to the head's interval" in first.message
    assert "`T1 =< T5`" in first.hint
    assert_renders(first, path)


def test_an_ordering_relates_the_time_variables(broken_dir):
    text = (broken_dir / "warn_unrelated_time.rules").read_text(encoding="utf-8")
    text = text.replace("[T5, T6])\n    =>", "[T5, T6]),\n    T2 =< T5, T6 =< T2\n    =>")
    result = check_rules(texts=[("fixed.rules", text)], use_cache=False)
    assert result.program is not None
    assert result.diagnostics == ()


def test_paper_rule_2_has_exactly_one_swapped_arguments_warning():
    result = check_rules([PAPER], use_cache=False)
    assert result.program is not None
    assert result.errors == ()
    (warning,) = result.diagnostics
    assert warning.severity == "warning"
    assert warning.code == "swapped-arguments"
    assert (warning.line, warning.column) == (20, 20)
    assert "the arguments of `within-horizontal-reach/2` look swapped" in warning.message
    assert "declared as within-horizontal-reach(Position: position, Part: part)" in warning.hint
    assert_renders(warning, PAPER)


def test_swapped_arguments_are_compiled_in_declared_order():
    program = check_rules([PAPER], use_cache=False).program
    (clause,) = [c for c in program.clauses if c.name == "horizontal_reach"]
    achieve = clause.head
    assert isinstance(achieve, Struct) and achieve.name == "achieve"
    reach = achieve.args[1]
    assert reach.name == "within-horizontal-reach"
    position, part = reach.args
    assert clause.var_names[position.slot] == "GoalPos"
    assert isinstance(part, Struct) and part.name == "$part"
    assert [clause.var_names[v.slot] for v in part.args] == ["Ag", "Hand"]
    # Rule 1 writes the same relation in the declared order and is left alone.
    (rule1,) = [c for c in program.clauses if c.name == "reach_far"]
    reach1 = rule1.body[2].term.args[1]
    assert rule1.var_names[reach1.args[0].slot] == "GoalPos"


def test_misspelt_function_inside_a_constraint_is_a_warning():
    text = (
        "rule r:\n"
        "    achieve(Ag, maximum(parallel(forward-axis-off(Ag.pelvis), direction-of(A, B))),"
        " [T1, T2])\n"
        "    => achieve(Ag, goal(A, B), [T1, T2]).\n"
        "data(X) :- ?within-view-of(point(1, 2), X.eyes).\n"
    )
    result = check_rules(texts=[("t.rules", text)], use_cache=False)
    assert result.program is not None
    (warning,) = result.warnings  # `point(1, 2)` is far from every name: plain data
    assert warning.code == "unknown-function"
    assert "`forward-axis-off/1` is not declared" in warning.message
    assert warning.hint == "did you mean `forward-axis-of`?"
    assert (warning.line, warning.column) == (2, 34)


def test_several_possible_swaps_are_reported_but_not_guessed():
    text = (
        "relation f4(A: part, B: position, C: part, D: position).\n"
        "p(Ag, P, Q) :- ?f4(P, Ag.left_hand, Q, Ag.right_hand),\n"
        "    ?within-view-of(P, Ag.eyes), ?within-view-of(Q, Ag.eyes).\n"
    )
    result = check_rules(texts=[("t.rules", text)], use_cache=False)
    (warning,) = result.warnings
    assert warning.code == "swapped-arguments"
    assert "do not match their declared types; left as written" in warning.message
    (query, _, _) = result.program.clauses[0].body
    ag = Var(0)
    assert query.term.args[1] == Struct("$part", (ag, "left_hand"))  # as written
    assert query.term.args[3] == Struct("$part", (ag, "right_hand"))
