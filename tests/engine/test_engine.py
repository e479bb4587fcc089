"""The Horn engine (paper §3.1: goals answered by resolution against the rules): solutions
in Prolog's order, unification, first-argument dispatch. Negation as failure, built-ins and
SWI-Prolog 9 arithmetic are in test_builtins.py, budgets and deep proofs in
test_engine_limits.py.
"""

from __future__ import annotations

import pytest
from helpers.engine_programs import APP, NUMS, answers, engine

from posplan.compiler.compile import compile_text
from posplan.compiler.json_io import program_from_json, program_to_json
from posplan.compiler.writer import term_text
from posplan.engine.engine import (
    Engine,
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
        {"X": "[]", "Y": "[1,2]"},
        {"X": "[1]", "Y": "[2]"},
        {"X": "[1,2]", "Y": "[]"},
    ]


def test_failure_backtracks_into_earlier_goals():
    got = answers(NUMS + "c(a).\nc(b).\n", "p(X), c(Y)")
    assert [(s["X"], s["Y"]) for s in got] == [
        ("1", "a"),
        ("1", "b"),
        ("2", "a"),
        ("2", "b"),
        ("3", "a"),
        ("3", "b"),
    ]
    assert answers(NUMS, "p(X), p(Y), X + Y =:= 4") == [
        {"X": "1", "Y": "3"},
        {"X": "2", "Y": "2"},
        {"X": "3", "Y": "1"},
    ]
    edges = "e(a, b).\ne(b, c).\ne(a, c).\ne(c, d).\ntwo(X, Z) :- e(X, Y), e(Y, Z).\n"
    assert [(s["X"], s["Z"]) for s in answers(edges, "two(X, Z)")] == [
        ("a", "c"),
        ("b", "d"),
        ("a", "d"),
    ]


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
        ("mk(f(1, g(B, [2])), A, B, T)", []),
        ("pair(f(1, 2), Z)", []),
        ("pair(Y, 1)", [{"Y": "f(1,1)"}]),
        ("pair(f(A, B), c)", [{"A": "c", "B": "c"}]),
        ("same(f(A, b), f(a, B))", [{"A": "a", "B": "b"}]),
        ("same(f(A), g(A))", []),
        ("first(L, x)", [{"L": "[x|_A]"}]),
        ("first([], x)", []),
        ("[H|T] = []", []),
        ("f(X, [1, Y|T]) = f(a, [Z, 2, 3])", [{"X": "a", "Y": "2", "T": "[3]", "Z": "1"}]),
        ("f(X, X) = f(a, b)", []),
        ("f(X, X) = f(Y, b)", [{"X": "b", "Y": "b"}]),
        ("X = f(Y, Y)", [{"X": "f(_A,_A)", "Y": "_A"}]),
        ("X = g(A, B, A), same(B, c)", [{"X": "g(_A,c,_A)", "A": "_A", "B": "c"}]),
    ],
)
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
        ("k(1, T)", ["int"]),
        ("k(1.0, T)", ["float"]),
        ("k(a, T)", ["atom"]),
        ('k("a", T)', ["string"]),
        ("k(f(x), T)", ["f1"]),
        ("k(f(A, B), T)", ["f2"]),
        ("k([A], T)", ["list"]),
        ("k([], T)", ["nil"]),
        ("k(2, T)", []),
        ("k(b, T)", []),
        ("k(f(y), T)", []),
        ("k(X, T)", ["int", "float", "atom", "string", "f1", "f2", "list", "nil"]),
    ],
)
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
        ("a0", ["0", "var", "again"]),
        ("a7", ["7", "var"]),
        ("9", ["19", "var"]),
        ("1", ["11", "var"]),
        ("1.0", ["20", "var"]),  # the integer 1 is not the float 1.0
        ("10.0", ["var", "29"]),
        ('"s3"', ["var", "33"]),
        ("s3", ["var"]),  # atom, not string
        ("c(4)", ["var", "44"]),
        ("c(0, 0)", ["var", "49"]),
        ("c(0, 1)", ["var"]),
        ("c(9)", ["var"]),
        ("zz", ["var"]),
        ("[zz]", ["var"]),
    ],
)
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


def test_a_program_read_back_from_json_answers_the_same():
    """Embedders load `posplan compile` output without the parser (DESIGN.md §5)."""
    import json

    program = compile_text("no prelude.\n" + APP + NUMS)
    again = program_from_json(json.loads(json.dumps(program_to_json(program))))
    goal = "app(X, Y, [1, 2]), p(Z), Z > 1"
    assert list(Engine(again).solve_text(goal)) == list(Engine(program).solve_text(goal))
    assert len(list(Engine(again).solve_text(goal))) == 6
