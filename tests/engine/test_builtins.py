"""The Horn engine's negation as failure, built-ins and arithmetic (paper §2.3: rules are
Horn clauses "as in Prolog"), each as SWI-Prolog 9 answers it: comparisons, the standard
order of terms, ``is/2`` and the errors of evaluation.
"""

from __future__ import annotations

import pytest
from helpers.engine_programs import NUMS, answers, engine, succeeds

from posplan.engine.errors import EvaluationError

pytestmark = pytest.mark.usefixtures("keep_recursion_limit")


# --- negation and built-ins --------------------------------------------------------------

NEG = NUMS + "r(X) :- p(X), \\+ (q(X), X > 1).\ns(X) :- p(X), not(q(X)).\n"


@pytest.mark.parametrize(
    ("goal", "expected"),
    [
        ("\\+ p(4)", [{}]),
        ("\\+ p(1)", []),
        ("not(p(1))", []),
        ("\\+ fail", [{}]),
        ("\\+ true", []),
        ("\\+ X = a", []),
        ("X = b, \\+ X = a", [{"X": "b"}]),
        ("p(X), not(q(X))", [{"X": "1"}, {"X": "3"}]),
        ("s(X)", [{"X": "1"}, {"X": "3"}]),
        ("r(X)", [{"X": "1"}, {"X": "3"}]),
        ("p(X), \\+ X > 1", [{"X": "1"}]),
        ("p(X), \\+ (q(X), X > 1)", [{"X": "1"}, {"X": "3"}]),
        ("p(X), \\+ (p(Y), Y > X)", [{"X": "3", "Y": "_A"}]),
        ("\\+ (p(X), X > 5)", [{"X": "_A"}]),  # nothing bound inside leaks out
    ],
)
def test_negation_as_failure(goal, expected):
    assert answers(NEG, goal) == expected


@pytest.mark.parametrize(
    ("goal", "holds"),
    [
        ("a = a", True),
        ("a = b", False),
        ("f(X) = f(a)", True),
        ("a \\= b", True),
        ("f(X) \\= f(a)", False),
        ("f(X, b) \\= f(a, X)", True),
        ("X == X", True),
        ("X == Y", False),
        ("f(a) == f(a)", True),
        ("1 == 1.0", False),
        ("X \\== Y", True),
        ("f(a) \\== f(a)", False),
        ("X = Y, X \\== Y", False),
        ("1.0 @< 1", True),
        ("1 @< 1.0", False),
        ("1 @< 1.5", True),
        ("2 @< 1.5", False),
        ("X @< 1", True),
        ('9 @< "a"', True),
        ('"z" @< a', True),
        ("z @< f(a)", True),
        ("f(b) @< g(a)", True),
        ("g(a) @< f(a, a)", True),
        ("[a] @< f(a, b, c)", True),
        ("f(a, b) @> f(a, a)", True),
        ("a @>= a", True),
        ("b @=< a", False),
        ("1 =:= 1.0", True),
        ("1 + 1 =:= 2", True),
        ("3 =\\= 4", True),
        ("2 =\\= 2.0", False),
        ("1 < 1.5", True),
        ("2 < 2", False),
        ("2 =< 2", True),
        ("3 > 2.5", True),
        ("2 >= 3", False),
        ("1 is 1.0", False),
        ("2 is 1 + 1", True),
        ("2.0 is 4 / 2", False),
    ],
)
def test_unification_order_and_comparison_builtins(goal, holds):
    assert succeeds("p(1).\n", goal) is holds


@pytest.mark.parametrize(
    ("expr", "value"),
    [
        ("7 / 2", "3.5"),
        ("6 / 2", "3"),
        ("-6 / 3", "-2"),
        ("7 / 2.0", "3.5"),
        ("-7 // 2", "-3"),
        ("7 // -2", "-3"),
        ("-7 mod 2", "1"),
        ("7 mod -2", "-1"),
        ("-7 rem 2", "-1"),
        ("7 rem -2", "1"),
        ("2 ** 3", "8"),
        ("2 ** -1", "0.5"),
        ("2 ** 3.0", "8.0"),
        ("2 ^ 3", "8"),
        ("1 + 2 * 3", "7"),
        ("5 - 3 - 1", "1"),
        ("2 - (3 - 1)", "0"),
        ("2 ** 100", "1267650600228229401496703205376"),
        ("min(2, 3.5)", "2"),
        ("max(2, 3.5)", "3.5"),
        ("abs(-3)", "3"),
        ("-(3)", "-3"),
        ("truncate(-2.5)", "-2"),
        ("round(-2.5)", "-3"),
        ("floor(-2.1)", "-3"),
        ("ceiling(2.1)", "3"),
        ("sqrt(4)", "2.0"),
        ("float(1)", "1.0"),
        ("0.1 + 0.2", "0.30000000000000004"),
        ("10.0 ** 16", "1.0e+16"),
        ("5.0e-7", "5.0e-7"),
        ("123456789012345.0", "123456789012345.0"),
        ("pi", "3.141592653589793"),
    ],
)
def test_is_evaluates_like_swi_prolog(expr, value):
    assert answers("p(1).\n", f"X is {expr}") == [{"X": value}]


def test_integer_rounds_half_away_from_zero_like_swi_prolog():
    # SWI-Prolog 9: integer(-2.5) =:= -3, integer(-0.5) =:= -1 (as round/1 does).
    assert answers("p(1).\n", "X is integer(-2.5), Y is integer(-0.5)") == [{"X": "-3", "Y": "-1"}]


@pytest.mark.parametrize(("expr", "value"), [("1.0e15", "1.0e+15"), ("2.5e15", "2.5e+15")])
def test_floats_from_1e15_are_written_with_an_exponent_like_swi_prolog(expr, value):
    # SWI-Prolog 9 writes 1.0e15 as 1.0e+15 (15 digits, then an exponent), not 16 digits.
    assert answers("p(1).\n", f"X is {expr}") == [{"X": value}]


@pytest.mark.parametrize(
    ("goal", "problem"),
    [
        ("X is Y + 1", "an unbound variable in an arithmetic expression"),
        ("Y < 1", "an unbound variable in an arithmetic expression"),
        ("X is a + 1", "`a` is not a number"),
        ("a < 1", "`a` is not a number"),
        ("X is [] + 1", "`[]` is not a number"),
        ("X is foo(1)", "`foo/1` is not an arithmetic function"),
        ("X is 1 / 0", "division by zero"),
        ("X is 5 mod 0", "division by zero in `mod`"),
        ("X is 1.5 mod 2", "`mod` needs integers"),
        ("X is sqrt(-1)", "undefined: sqrt(-1)"),
    ],
)
def test_arithmetic_errors_name_the_problem(goal, problem):
    e = engine("p(1).\n")
    with pytest.raises(EvaluationError) as info:
        list(e.solve_text(goal))
    assert info.value.render().startswith(f"error: arithmetic: {problem}")
    assert e.trail == []
    assert list(e.solve_text("p(X)")) == [{"X": "1"}]  # still usable


def test_an_arithmetic_error_names_the_predicate_it_happened_in():
    e = engine("half(X, Y) :- Y is X / 0.\n")
    with pytest.raises(EvaluationError) as info:
        list(e.solve_text("half(4, Y)"))
    assert info.value.frames[0].key == "half/2"
    assert info.value.frames[0].args[0] == 4
    assert "in half(4,_A) (clause at <text>:2:1)" in info.value.render()
    unbound = engine("p(X) :- Y is X + 1, Y > 0.\n")
    with pytest.raises(EvaluationError, match="unbound") as info:
        list(unbound.solve_text("p(Z)"))
    assert "= help: bind its variables first" in info.value.render()


@pytest.mark.parametrize(
    "expr",
    [
        "0 ** -1",
        "0.0 ** -1",
        "2.0 ** 1024",
        "exp(1000)",
        "float(10 ** 400)",
        "10 ** 400 * 1.0",
        "(-8) ** 0.5",
        "cos(inf)",
        "1.0e308 * 10",
    ],
)
def test_every_failing_evaluation_is_an_evaluation_error(expr):
    # SWI-Prolog: zero_divisor, float_overflow or undefined; never a Python exception, a
    # complex number or an infinity.
    with pytest.raises(EvaluationError):
        list(engine("p(1).\n").solve_text(f"X is {expr}"))


def test_standard_order_tells_negative_zero_from_zero_like_swi_prolog():
    text = "z(0.0, pos).\nz(-0.0, neg).\n"
    assert not succeeds(text, "0.0 == -0.0")
    assert succeeds(text, "-0.0 @< 0.0")
    assert answers(text, "z(-0.0, W)") == [{"W": "neg"}]
