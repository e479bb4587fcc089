"""Small Horn programs and helpers shared by the engine's tests."""

from __future__ import annotations

from posplan.compiler.compile import compile_text
from posplan.engine.engine import Engine
from posplan.engine.errors import Budgets

APP = "app([], L, L).\napp([H|T], L, [H|R]) :- app(T, L, R).\n"
NUMS = "p(1).\np(2).\np(3).\nq(2).\n"
COUNT = "down(0).\ndown(N) :- N > 0, M is N - 1, down(M).\n"
# Ten digits chosen ten times over: 10^10 shallow choices, so only the clock can stop it.
DIGITS = "".join(f"d({i}).\n" for i in range(10)) + (
    "num(N) :- d(A), d(B), d(C), d(D), d(E), d(F), d(G), d(H), d(I), d(J),\n"
    "    N is A + B + C + D + E + F + G + H + I + J.\n"
    "r :- num(N), N < 0.\n"
)


def engine(text: str, budgets: Budgets | None = None) -> Engine:
    return Engine(compile_text("no prelude.\n" + text), budgets)


def answers(text: str, goal: str, budgets: Budgets | None = None) -> list[dict[str, str]]:
    return list(engine(text, budgets).solve_text(goal))


def succeeds(text: str, goal: str) -> bool:
    return bool(answers(text, goal))
