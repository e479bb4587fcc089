"""The Horn engine's limits (paper §3.1): step, depth and time budgets, deep proofs and
long lists, and goals outside the pure Horn part.
"""

from __future__ import annotations

import sys
import time

import pytest
from helpers.engine_programs import COUNT, DIGITS, engine

from posplan.compiler.compile import compile_text
from posplan.engine.deep import SHALLOW_LIMIT, run_deep
from posplan.engine.engine import Engine
from posplan.engine.errors import KEPT_FRAMES, BudgetExceeded, Budgets, NotHornError

pytestmark = pytest.mark.usefixtures("keep_recursion_limit")


# --- budgets -----------------------------------------------------------------------------


def test_the_step_budget_names_the_looping_predicate():
    e = engine("loop :- loop.\n", Budgets(steps=1000))
    with pytest.raises(BudgetExceeded) as info:
        list(e.solve_text("loop"))
    err = info.value
    assert (err.kind, err.limit, err.goal) == ("steps", 1000, "loop")
    assert len(err.frames) == KEPT_FRAMES and err.dropped > 900
    assert {f.key for f in err.frames} == {"loop/0"}
    text = err.render()
    assert text.startswith("error: the steps budget (1000 steps) ran out while solving loop\n")
    assert "called from loop (clause at <text>:2:1) (x11)" in text and "--max-steps" in text
    assert e.trail == []


def test_the_depth_budget_shows_the_chain_of_calls():
    e = engine("d(N) :- M is N + 1, d(M).\n", Budgets(depth=50))
    with pytest.raises(BudgetExceeded) as info:
        list(e.solve_text("d(0)"))
    err = info.value
    assert (err.kind, err.limit, err.goal) == ("depth", 50, "d(50)")
    assert [f.args for f in err.frames[:3]] == [(50,), (49,), (48,)]
    assert err.frames[0].clause is None and err.frames[1].clause.origin.line == 2
    assert "called from d(49) (clause at <text>:2:1)" in err.render()
    assert "--max-depth" in err.render()


def test_the_time_budget_stops_a_shallow_endless_search():
    e = engine(DIGITS, Budgets(steps=10**12, depth=10**6, seconds=0.2))
    start = time.perf_counter()
    with pytest.raises(BudgetExceeded) as info:
        list(e.solve_text("r"))
    assert info.value.kind == "seconds" and info.value.limit == 0.2
    assert time.perf_counter() - start < 3.0
    assert "--timeout" in info.value.render() and e.trail == []


def test_deep_recursion_succeeds_on_a_deep_thread_and_is_capped_elsewhere():
    e = engine(COUNT)
    assert run_deep(lambda: list(e.solve_text("down(50000)"))) == [{}]
    with pytest.raises(BudgetExceeded) as info:
        list(e.solve_text("down(50000)"))  # the main thread: capped, not crashed
    assert (info.value.kind, info.value.limit) == ("depth", SHALLOW_LIMIT)
    assert e.trail == []
    assert list(e.solve_text("down(100)")) == [{}]


def test_a_long_list_built_by_rules_unifies_and_compares_without_recursion_errors():
    text = (
        "mk(0, []).\nmk(N, [N|T]) :- N > 0, M is N - 1, mk(M, T).\n"
        "len([], N, N).\nlen([_|T], A, N) :- B is A + 1, len(T, B, N).\n"
        "t(A, B, N) :- mk(100000, L), mk(100000, M), L = M, L == M, M = [A, B|_],"
        " len(L, 0, N).\n"
    )
    e = engine(text, Budgets(depth=250_000))
    assert run_deep(lambda: list(e.solve_text("t(A, B, N)"))) == [
        {"A": "100000", "B": "99999", "N": "100000"}
    ]


def test_a_long_list_in_a_fact_compiles():
    items = ",".join(str(i) for i in range(200))
    e = engine(f"big([{items}]).\n")
    assert list(e.solve_text("big([A, B|_])")) == [{"A": "0", "B": "1"}]


@pytest.mark.parametrize("n", [300, 100_000])
def test_a_long_list_in_a_goal_compiles(n):
    items = ",".join(str(i) for i in range(n))
    e = engine("same(X, X).\n")
    assert list(e.solve_text(f"same([{items}], [A, B|_])")) == [{"A": "0", "B": "1"}]


def test_solve_text_with_a_limit_stops_searching_once_it_has_enough():
    e = engine("q(1).\nq(X) :- X is 1 / 0.\n")
    assert list(e.solve_text("q(X)", limit=1)) == [{"X": "1"}]


def test_a_deep_query_leaves_the_recursion_limit_as_it_found_it():
    before = sys.getrecursionlimit()
    e = engine(COUNT)
    assert run_deep(lambda: list(e.solve_text("down(10)"))) == [{}]
    assert sys.getrecursionlimit() == before


# --- goals outside the pure Horn part ------------------------------------------------------

PLANNING = """
rule stand_reach [comfort = 3]:
    achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
helper(1).
sees(X) :- ?within-view-of(X, agent.eyes).
uses(X) :- helper(X), sees(X).
"""


@pytest.mark.parametrize(
    ("goal", "key"),
    [
        ("helper(X), achieve(A, B, C)", "achieve/3"),
        ("sees(X)", "sees/1"),
        ("uses(X)", "uses/1"),
        ("helper(X), \\+ sees(X)", "sees/1"),
    ],
)
def test_a_goal_calling_a_planning_or_world_predicate_is_not_horn(goal, key):
    e = Engine(compile_text(PLANNING))
    assert list(e.solve_text("helper(X)")) == [{"X": "1"}]
    with pytest.raises(NotHornError) as info:
        list(e.solve_text(goal))
    assert info.value.key == key
    assert f"`{key}` is not part of the pure Horn program" in info.value.render()
    assert "the planner runs the rest" in info.value.render()


def test_a_not_horn_error_points_into_the_goal_itself():
    e = Engine(compile_text(PLANNING))
    with pytest.raises(NotHornError) as info:
        list(e.solve_text("helper(X), achieve(A, B, C)"))
    assert info.value.message.startswith("<goal>:1:12: ")


def test_a_query_of_a_horn_predicate_is_a_call_and_one_of_the_world_is_not_horn():
    e = Engine(compile_text("relation seen(X: term).\np(1).\n"))
    assert list(e.solve_text("?p(X)")) == [{"X": "1"}]
    assert list(e.solve_text("p(X), ?not p(2)")) == [{"X": "1"}]
    for goal in ["?seen(X)", "p(X), ?seen(X)"]:
        with pytest.raises(NotHornError, match="a query of the world") as info:
            list(e.solve_text(goal))
        assert "the world answers it when planning" in info.value.render()
