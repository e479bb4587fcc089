"""Predicates of facts stored as data (posplan.engine.fact_table): the same answers, in the
same order, with the same fresh variables as the generated code gives the same clauses;
indexes on the first and on later arguments; no code per fact; and compiling a program
bounded by the engine's budgets.
"""

from __future__ import annotations

import time

import pytest
from helpers.engine_programs import engine
from hypothesis import given, settings
from hypothesis import strategies as st

from posplan.compiler.compile import compile_text
from posplan.engine.codegen import INLINE_KEYS
from posplan.engine.engine import Engine
from posplan.engine.errors import BudgetExceeded, Budgets, EvaluationError
from posplan.engine.fact_table import INDEX_FROM, FactTable
from posplan.errors import PosplanError

pytestmark = pytest.mark.usefixtures("keep_recursion_limit")


def as_rules(text: str) -> str:
    """The same clauses with a body, which the engine compiles to code, not to a table."""
    return text.replace(").\n", ") :- true.\n")


def tables(e) -> list[FactTable]:
    return [value for value in e.ns.values() if isinstance(value, FactTable)]


# --- the same answers as code ------------------------------------------------------------

ATOMIC = st.sampled_from(["a", "b", "'B c'", "1", "2", "1.0", "-0.0", "0.0", '"s"', "[]"])
VARS = st.sampled_from(["X", "Y", "_"])


def terms(depth: int = 2) -> st.SearchStrategy[str]:
    if depth == 0:
        return st.one_of(ATOMIC, VARS)
    sub = terms(depth - 1)
    return st.one_of(
        ATOMIC,
        VARS,
        st.builds(
            lambda f, a: f"{f}({', '.join(a)})",
            st.sampled_from(["f", "g"]),
            st.lists(sub, min_size=1, max_size=2),
        ),
        st.builds(lambda a: f"[{', '.join(a)}]", st.lists(sub, min_size=1, max_size=3)),
    )


FACTS = st.lists(st.tuples(terms(), terms()), min_size=1, max_size=2 * INDEX_FROM)
#: Goals that tell fresh variables apart by age (@<) and by identity (==).
GOALS = [
    "t(A, B)",
    "t(A, B), A @< B",
    "t(A, A)",
    "t(f(A), B), B == A",
    "t(a, B)",
    "t(A, b)",
    "t(A, 1.0)",
    "t([A|T], B)",
    "t(A, B), t(B, C), A @< C",
    "t(g(A, B), C)",
    "t(-0.0, B)",
]


@settings(max_examples=60, deadline=None, derandomize=True)
@given(facts=FACTS, extra=st.booleans())
def test_a_table_answers_exactly_as_the_generated_code_does(facts, extra):
    text = "".join(f"t({a}, {b}).\n" for a, b in facts)
    if extra:  # a rule among the facts: a table of data and code
        text += "t(r, R) :- R = rule.\n"
    table, code = engine(text), engine(as_rules(text))
    assert bool(tables(table)) == (not extra or len(facts) > INLINE_KEYS)
    assert not tables(code) or len(facts) + extra > INLINE_KEYS  # many keys: a table
    for goal in GOALS:
        assert outcome(table, goal) == outcome(code, goal), goal


def outcome(e, goal: str) -> list[dict[str, str]] | str:
    """The answers, or the error's class (a cyclic answer cannot be written)."""
    try:
        return list(e.solve_text(goal))
    except PosplanError as err:
        return type(err).__name__


def test_facts_and_rules_keep_their_order_in_one_table():
    text = "".join(f"m(k{i}, {i}).\n" for i in range(20))
    text += "m(X, rule) :- X = k3.\n" + "".join(f"m(k{i}, {i}).\n" for i in range(20, 30))
    e = engine(text)
    assert len(tables(e)) == 1
    assert [s["N"] for s in e.solve_text("m(k3, N)")] == ["3", "rule"]
    assert [s["N"] for s in e.solve_text("m(K, N)")][19:22] == ["19", "rule", "20"]


# --- indexes -----------------------------------------------------------------------------

PARTS = "".join(f"part(p{i}, kind{i % 7}, {i}).\n" for i in range(200)) + "part(X, any, X).\n"


def test_a_later_argument_is_indexed_when_the_first_is_unbound():
    e = engine(PARTS)
    (table,) = tables(e)
    got = [s["P"] for s in e.solve_text("part(P, kind3, N)")]
    assert got == [f"p{i}" for i in range(200) if i % 7 == 3]
    assert 1 in table._by_arg  # built on demand, for the second argument
    assert len(table.candidates(("X", "kind3", "Y"))) < 40
    assert [s["N"] for s in e.solve_text("part(p5, K, N)")] == ["5", "p5"]
    assert [s["P"] for s in e.solve_text("part(P, any, 7)")] == ["7"]
    assert [s["P"] for s in e.solve_text("part(P, kind3, 3)")] == ["p3"]


def test_no_code_is_generated_per_fact():
    small = engine("".join(f"f({i}, x{i}).\n" for i in range(10)))
    large = engine("".join(f"f({i}, x{i}).\n" for i in range(5000)))
    assert small.ns.keys() == large.ns.keys()
    assert [s["X"] for s in large.solve_text("f(4321, X)")] == ["x4321"]


# --- budgets cover compiling -------------------------------------------------------------


def test_the_time_budget_covers_compiling_the_program():
    text = "".join(f"f({i}, x{i}).\n" for i in range(3000))
    text += "".join(f"g({i}) :- f({i}, _).\n" for i in range(3000))
    with pytest.raises(BudgetExceeded) as caught:
        Engine(compile_text("no prelude.\n" + text), Budgets(seconds=5.0), time.perf_counter() - 10)
    err = caught.value
    assert err.kind == "seconds" and err.stage.startswith("compiling the rules")
    assert "while compiling the rules for the engine" in err.message
    assert "--timeout" in err.hint and "compiling" in err.hint


def test_the_step_budget_covers_compiling_the_program():
    text = "".join(f"f({i}, x{i}).\n" for i in range(5000))
    with pytest.raises(BudgetExceeded) as caught:
        engine(text, Budgets(steps=1000))
    assert caught.value.kind == "steps" and "--max-steps" in caught.value.hint
    assert "compiling the rules for the engine" in caught.value.render()
    engine(text, Budgets(steps=100_000))  # enough for it


def test_an_error_in_a_rule_of_a_table_names_the_rule_and_its_callers():
    text = "".join(f"m(k{i}, {i}).\n" for i in range(12))
    text += "m(bad, N) :- N is foo + 1.\nuse(K, N) :- m(K, N).\n"
    e = engine(text)
    assert tables(e)
    with pytest.raises(EvaluationError) as caught:
        list(e.solve_text("use(bad, N)"))
    frames = caught.value.frames
    assert [f.key for f in frames][:2] == ["m/2", "m/2"]  # the rule, then the table's call
    assert frames[0].clause is not None and frames[0].clause.origin.line == 14
    assert "use/2" in [f.key for f in frames]
