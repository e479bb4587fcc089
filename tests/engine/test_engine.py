"""The Horn engine (paper §3.1: goals answered by resolution against the rules): solutions
in Prolog's order, unification, first-argument dispatch, negation as failure, built-ins and
SWI-Prolog 9 arithmetic. Budgets and deep proofs are in test_engine_limits.py.
"""

from __future__ import annotations

import pytest
from helpers.engine_programs import APP, NUMS, answers, engine, succeeds

from posplan.compiler.compile import compile_text
from posplan.compiler.writer import term_text
from posplan.engine.engine import (
    Engine,
    EvaluationError,
    values_of,
)
from posplan.engine.fact_table import FactTable
from posplan.engine.query import compile_goal

pytestmark = pytest.mark.usefixtures("keep_recursion_limit")


# --- order, backtracking, bindings -------------------------------------------------------


def test_clauses_answer_in_their_order_and_recursion_enumerates_like_prolog():
    assert [s["X"] for s in answers(NUMS + "r(X) :- q(X).\nr(9).\n", "p(X)")] == ["1", "2", "3"]
    assert answers(NUMS + "r(X) :- q(X).\nr(9).\n", "r(X)") == [{"X": "2"}, {"X": "9"}]
    assert answers(APP, "app(X, Y, [1, 2])") == [
        {"X": "[]", "Y": "[1,2]"}, {"X": "[1]", "Y": "[2]"}, {"X": "[1,2]", "Y": "[]"},
    ]  # fmt: skip


def test_failure_backtracks_into_earlier_goals():
    got = answers(NUMS + "c(a).\nc(b).\n", "p(X), c(Y)")
    assert [(s["X"], s["Y"]) for s in got] == [
        ("1", "a"), ("1", "b"), ("2", "a"), ("2", "b"), ("3", "a"), ("3", "b"),
    ]  # fmt: skip
    assert answers(NUMS, "p(X), p(Y), X + Y =:= 4") == [
        {"X": "1", "Y": "3"}, {"X": "2", "Y": "2"}, {"X": "3", "Y": "1"},
    ]  # fmt: skip
    edges = "e(a, b).\ne(b, c).\ne(a, c).\ne(c, d).\ntwo(X, Z) :- e(X, Y), e(Y, Z).\n"
    assert [(s["X"], s["Z"]) for s in answers(edges, "two(X, Z)")] == [
        ("a", "c"), ("b", "d"), ("a", "d"),
    ]  # fmt: skip


def test_bindings_are_undone_between_solutions():
    text = "r(X, Y) :- X = f(Y).\nr(X, Y) :- Y = 2.\n"
    # The second solution's X is unbound again: the first clause's binding was undone.
    assert answers(text, "r(X, Y)") == [{"X": "f(_A)", "Y": "_A"}, {"X": "_A", "Y": "2"}]
    e = engine(APP)
    goal = compile_goal(e.program, "app(X, Y, [a, b])")
    seen = [term_text(values_of(v)[0]) for v in e.solve(goal)]
    assert seen == ["[]", "[a]", "[a,b]"]
    assert e.trail == []


def test_leaving_solve_early_undoes_every_binding():
    e = engine(APP)
    goal = compile_goal(e.program, "app(X, Y, [1, 2, 3])")
    for values in e.solve(goal):
        assert term_text(values_of(values)[0]) == "[]"
        break
    assert e.trail == []
    it = e.solve(goal)
    refs = next(it)
    assert e.trail and refs[0].val is not None  # bound while the solution is current
    it.close()
    assert e.trail == [] and all(r.val is None for r in refs)
    assert [s["X"] for s in e.solve_text("app(X, _, [1, 2, 3])", limit=2)] == ["[]", "[1]"]
    assert e.trail == []


# --- unification ------------------------------------------------------------------------

MK = "mk(f(A, g(B, [A|T])), A, B, T).\nsame(X, X).\npair(f(X, X), X).\nfirst([H|_], H).\n"


@pytest.mark.parametrize(
    ("goal", "expected"),
    [
        ("mk(X, 1, 2, [])", [{"X": "f(1,g(2,[1]))"}]),  # head builds into an unbound arg
        ("mk(f(1, g(2, [1, 3])), A, B, T)", [{"A": "1", "B": "2", "T": "[3]"}]),
        ("mk(f(P, Q), 1, 2, c)", [{"P": "1", "Q": "g(2,[1|c])"}]),
        ("mk(f(1, g(B, [2])), A, B, T)", []), ("pair(f(1, 2), Z)", []),
        ("pair(Y, 1)", [{"Y": "f(1,1)"}]), ("pair(f(A, B), c)", [{"A": "c", "B": "c"}]),
        ("same(f(A, b), f(a, B))", [{"A": "a", "B": "b"}]), ("same(f(A), g(A))", []),
        ("first(L, x)", [{"L": "[x|_A]"}]), ("first([], x)", []), ("[H|T] = []", []),
        ("f(X, [1, Y|T]) = f(a, [Z, 2, 3])", [{"X": "a", "Y": "2", "T": "[3]", "Z": "1"}]),
        ("f(X, X) = f(a, b)", []), ("f(X, X) = f(Y, b)", [{"X": "b", "Y": "b"}]),
        ("X = f(Y, Y)", [{"X": "f(_A,_A)", "Y": "_A"}]),
        ("X = g(A, B, A), same(B, c)", [{"X": "g(_A,c,_A)", "A": "_A", "B": "c"}]),
    ],
)  # fmt: skip
def test_unification_of_nested_terms_and_lists(goal, expected):
    assert answers(MK, goal) == expected


def test_shared_variables_in_an_answer_keep_one_name():
    assert answers("t(X) :- X = f(Y, Y).\n", "t(X)") == [{"X": "f(_A,_A)"}]
    assert answers("t(X, Y) :- X = [A, B], Y = g(B, A).\n", "t(X, Y)") == [
        {"X": "[_A,_B]", "Y": "g(_B,_A)"}
    ]


# --- first-argument dispatch -------------------------------------------------------------

INLINE = (
    'k(1, int).\nk(1.0, float).\nk(a, atom).\nk("a", string).\n'
    "k(f(x), f1).\nk(f(x, y), f2).\nk([a], list).\nk([], nil).\n"
)


def is_table(e: Engine) -> bool:
    return any(isinstance(value, FactTable) for value in e.ns.values())


def as_rules(text: str) -> str:
    """The same clauses with a body (`:- true`), which are code, not rows of a table."""
    return text.replace(").\n", ") :- true.\n")


@pytest.mark.parametrize(
    ("goal", "expected"),
    [
        ("k(1, T)", ["int"]), ("k(1.0, T)", ["float"]), ("k(a, T)", ["atom"]),
        ('k("a", T)', ["string"]), ("k(f(x), T)", ["f1"]), ("k(f(A, B), T)", ["f2"]),
        ("k([A], T)", ["list"]), ("k([], T)", ["nil"]), ("k(2, T)", []), ("k(b, T)", []),
        ("k(f(y), T)", []),
        ("k(X, T)", ["int", "float", "atom", "string", "f1", "f2", "list", "nil"]),
    ],
)  # fmt: skip
def test_if_chain_dispatch_on_every_kind_of_first_argument(goal, expected):
    e = engine(as_rules(INLINE))
    assert not is_table(e)
    assert [s["T"] for s in e.solve_text(goal)] == expected
    facts = engine(INLINE)  # the same facts as a table: the same answers
    assert is_table(facts)
    assert [s["T"] for s in facts.solve_text(goal)] == expected


# 50 facts with distinct first arguments of every kind, a variable-first clause among them
# (position 25) and a second clause for the first key at the end.
TABLE_KEYS = (
    [f"a{i}" for i in range(10)]
    + [str(i) for i in range(10)]
    + [f"{i}.0" for i in range(1, 11)]
    + [f'"s{i}"' for i in range(10)]
    + [f"c({i})" for i in range(9)]
    + ["c(0, 0)"]
)
TABLE = (
    "".join(f"t({k}, {n}).\n" for n, k in enumerate(TABLE_KEYS[:25]))
    + "t(_, var).\n"
    + "".join(f"t({k}, {n}).\n" for n, k in enumerate(TABLE_KEYS[25:], 25))
    + "t(a0, again).\n"
)


def test_table_dispatch_keeps_clause_order_with_an_unbound_first_argument():
    e = engine(TABLE)
    assert len(TABLE_KEYS) == 50 and is_table(e)
    keys = [k.replace(" ", "") for k in TABLE_KEYS]
    want = [(k, str(n)) for n, k in enumerate(keys[:25])] + [("_A", "var")]
    want += [(k, str(n)) for n, k in enumerate(keys[25:], 25)] + [("a0", "again")]
    assert [(s["X"], s["N"]) for s in e.solve_text("t(X, N)")] == want


@pytest.mark.parametrize(
    ("first", "expected"),
    [
        ("a0", ["0", "var", "again"]), ("a7", ["7", "var"]), ("9", ["19", "var"]),
        ("1", ["11", "var"]), ("1.0", ["20", "var"]),  # the integer 1 is not the float 1.0
        ("10.0", ["var", "29"]), ('"s3"', ["var", "33"]), ("s3", ["var"]),  # atom, not string
        ("c(4)", ["var", "44"]), ("c(0, 0)", ["var", "49"]), ("c(0, 1)", ["var"]),
        ("c(9)", ["var"]), ("zz", ["var"]), ("[zz]", ["var"]),
    ],
)  # fmt: skip
def test_table_dispatch_finds_each_first_argument(first, expected):
    assert [s["N"] for s in engine(TABLE).solve_text(f"t({first}, N)")] == expected


@pytest.mark.parametrize(("n", "facts"), [(8, False), (9, False), (8, True), (9, True)])
def test_dispatch_either_side_of_the_inline_limit(n, facts):
    text = "".join(f"u(k{i}, {i}).\n" for i in range(n - 1))
    text += f"u(X, any).\nu(k{n - 1}, last).\n"  # n distinct first arguments in all
    e = engine(text if facts else as_rules(text))
    assert is_table(e) == (facts or n > 8)
    assert [s["V"] for s in e.solve_text("u(k0, V)")] == ["0", "any"]
    assert [s["V"] for s in e.solve_text(f"u(k{n - 1}, V)")] == ["any", "last"]
    assert [s["V"] for s in e.solve_text("u(nope, V)")] == ["any"]
    assert len(list(e.solve_text("u(K, V)"))) == n + 1


def test_predicates_whose_every_clause_fails_have_no_solutions():
    text = "p(X) :- q(X), fail.\np(_) :- fail.\nq(1).\n"
    text += "".join(f"t(k{i}) :- fail.\n" for i in range(12))
    assert answers(text, "p(X)") == [] and answers(text, "p(1)") == []
    assert answers(text, "t(X)") == [] and answers(text, "t(k3)") == []
    assert answers(text, "q(X), fail") == []


# --- negation and built-ins --------------------------------------------------------------

NEG = NUMS + "r(X) :- p(X), \\+ (q(X), X > 1).\ns(X) :- p(X), not(q(X)).\n"


@pytest.mark.parametrize(
    ("goal", "expected"),
    [
        ("\\+ p(4)", [{}]), ("\\+ p(1)", []), ("not(p(1))", []), ("\\+ fail", [{}]),
        ("\\+ true", []), ("\\+ X = a", []), ("X = b, \\+ X = a", [{"X": "b"}]),
        ("p(X), not(q(X))", [{"X": "1"}, {"X": "3"}]), ("s(X)", [{"X": "1"}, {"X": "3"}]),
        ("r(X)", [{"X": "1"}, {"X": "3"}]), ("p(X), \\+ X > 1", [{"X": "1"}]),
        ("p(X), \\+ (q(X), X > 1)", [{"X": "1"}, {"X": "3"}]),
        ("p(X), \\+ (p(Y), Y > X)", [{"X": "3", "Y": "_A"}]),
        ("\\+ (p(X), X > 5)", [{"X": "_A"}]),  # nothing bound inside leaks out
    ],
)  # fmt: skip
def test_negation_as_failure(goal, expected):
    assert answers(NEG, goal) == expected


@pytest.mark.parametrize(
    ("goal", "holds"),
    [
        ("a = a", True), ("a = b", False), ("f(X) = f(a)", True),
        ("a \\= b", True), ("f(X) \\= f(a)", False), ("f(X, b) \\= f(a, X)", True),
        ("X == X", True), ("X == Y", False), ("f(a) == f(a)", True), ("1 == 1.0", False),
        ("X \\== Y", True), ("f(a) \\== f(a)", False), ("X = Y, X \\== Y", False),
        ("1.0 @< 1", True), ("1 @< 1.0", False), ("1 @< 1.5", True), ("2 @< 1.5", False),
        ("X @< 1", True), ('9 @< "a"', True), ('"z" @< a', True), ("z @< f(a)", True),
        ("f(b) @< g(a)", True), ("g(a) @< f(a, a)", True), ("[a] @< f(a, b, c)", True),
        ("f(a, b) @> f(a, a)", True), ("a @>= a", True), ("b @=< a", False),
        ("1 =:= 1.0", True), ("1 + 1 =:= 2", True), ("3 =\\= 4", True), ("2 =\\= 2.0", False),
        ("1 < 1.5", True), ("2 < 2", False), ("2 =< 2", True), ("3 > 2.5", True),
        ("2 >= 3", False), ("1 is 1.0", False), ("2 is 1 + 1", True), ("2.0 is 4 / 2", False),
    ],
)  # fmt: skip
def test_unification_order_and_comparison_builtins(goal, holds):
    assert succeeds("p(1).\n", goal) is holds


@pytest.mark.parametrize(
    ("expr", "value"),
    [
        ("7 / 2", "3.5"), ("6 / 2", "3"), ("-6 / 3", "-2"), ("7 / 2.0", "3.5"),
        ("-7 // 2", "-3"), ("7 // -2", "-3"), ("-7 mod 2", "1"), ("7 mod -2", "-1"),
        ("-7 rem 2", "-1"), ("7 rem -2", "1"), ("2 ** 3", "8"), ("2 ** -1", "0.5"),
        ("2 ** 3.0", "8.0"), ("2 ^ 3", "8"), ("1 + 2 * 3", "7"), ("5 - 3 - 1", "1"),
        ("2 - (3 - 1)", "0"), ("2 ** 100", "1267650600228229401496703205376"),
        ("min(2, 3.5)", "2"), ("max(2, 3.5)", "3.5"), ("abs(-3)", "3"), ("-(3)", "-3"),
        ("truncate(-2.5)", "-2"), ("round(-2.5)", "-3"), ("floor(-2.1)", "-3"),
        ("ceiling(2.1)", "3"), ("sqrt(4)", "2.0"), ("float(1)", "1.0"),
        ("0.1 + 0.2", "0.30000000000000004"), ("10.0 ** 16", "1.0e+16"), ("5.0e-7", "5.0e-7"),
        ("123456789012345.0", "123456789012345.0"), ("pi", "3.141592653589793"),
    ],
)  # fmt: skip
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
    ["0 ** -1", "0.0 ** -1", "2.0 ** 1024", "exp(1000)", "float(10 ** 400)",
     "10 ** 400 * 1.0", "(-8) ** 0.5", "cos(inf)", "1.0e308 * 10"],
)  # fmt: skip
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


def test_a_program_read_back_from_json_answers_the_same():
    """Embedders load `posplan compile` output without the parser (DESIGN.md §5)."""
    import json

    from posplan.compiler.program import Program

    program = compile_text("no prelude.\n" + APP + NUMS)
    again = Program.from_json(json.loads(json.dumps(program.to_json())))
    goal = "app(X, Y, [1, 2]), p(Z), Z > 1"
    assert list(Engine(again).solve_text(goal)) == list(Engine(program).solve_text(goal))
    assert len(list(Engine(again).solve_text(goal))) == 6
