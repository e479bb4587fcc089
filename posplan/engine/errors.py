"""What the Horn engine reports when it cannot answer (paper §3.1): its budgets, and the
errors that name the goal and the chain of calls that led to it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from posplan.compiler.program import Clause, Origin
from posplan.compiler.terms import Struct, Term
from posplan.engine.runtime import resolve
from posplan.errors import PosplanError

#: How many frames of the predicate chain an error shows (innermost first).
KEPT_FRAMES = 12


@dataclass(frozen=True)
class Budgets:
    """Search limits: inference steps, proof depth (nested calls) and wall time (s)."""

    steps: int = 50_000_000
    depth: int = 100_000
    seconds: float = 120.0


@dataclass(frozen=True)
class Frame:
    """One call on the chain that led to an error: the predicate, the clause that was
    running (None if its head was still being matched) and the call's arguments.
    """

    key: str
    clause: Clause | None
    args: tuple[Term, ...]

    def __str__(self) -> str:
        goal = goal_text(self.key, self.args)
        where = f" (clause at {self.clause.origin})" if self.clause is not None else ""
        return f"{goal}{where}"


class EngineError(PosplanError):
    """A goal could not be answered: a budget ran out or arithmetic failed. ``frames`` is
    the predicate chain, innermost first; ``dropped`` counts the frames left out.
    """

    def __init__(self, message: str, hint: str = "") -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint
        self.frames: list[Frame] = []
        self.dropped = 0

    def render(self) -> str:
        lines = [f"error: {self.message}"]
        shown = [str(f) for f in self.frames if not f.key.startswith("posplan_goal")]
        n = 0
        while n < len(shown):
            run = 1  # a recursive rule repeats one frame: say it once, with a count
            while n + run < len(shown) and shown[n + run] == shown[n]:
                run += 1
            times = f" (x{run})" if run > 1 else ""
            lines.append(f"  {'in' if n == 0 else 'called from'} {shown[n]}{times}")
            n += run
        if self.dropped:
            lines.append(f"  ... and {self.dropped} more calls")
        if self.hint:
            lines.append(f"  = help: {self.hint}")
        return "\n".join(lines)


class BudgetExceeded(EngineError):
    """The step, depth or time budget ran out; ``kind`` says which, ``goal`` what was being
    solved (or, for a budget that ran out before any goal, ``stage`` the stage).
    """

    HINTS = {
        "steps": "raise it with --max-steps, or look for a rule that calls itself "
        "without getting closer to a base case",
        "depth": "raise it with --max-depth, or look for left recursion "
        "(a rule whose first goal calls the rule itself)",
        "seconds": "raise it with --timeout",
    }

    def __init__(self, kind: str, limit: float, goal: str, stage: str = "") -> None:
        unit = {"steps": "steps", "depth": "nested calls", "seconds": "s"}[kind]
        doing = f"while {stage}" if stage else f"while solving {goal}"
        hint = self.HINTS[kind]
        if stage:  # no goal ran yet: a loop in the rules is not the cause
            hint = hint.split(", or ")[0] + " (compiling the rules counts against it)"
        super().__init__(f"the {kind} budget ({limit:g} {unit}) ran out {doing}", hint)
        self.kind = kind
        self.limit = limit
        self.goal = goal
        self.stage = stage


class CompileBudget:
    """The step and time budgets applied to compiling a program for the engine: every
    clause indexed, stored or turned into code costs steps, and the clock runs from
    ``started`` (``time.perf_counter``), so no stage before the first goal runs unbounded.
    """

    #: Steps between two looks at the clock.
    CHECK_EVERY = 2048

    def __init__(self, budgets: Budgets, started: float) -> None:
        self.budgets = budgets
        self.deadline = started + budgets.seconds
        self.steps = 0
        # The first look after CHECK_EVERY steps: a small program is compiled before the
        # clock could tell, and its goals meet the budgets as they always did.
        self._next_check = self.CHECK_EVERY

    def spend(self, steps: int, stage: str) -> None:
        """Count ``steps`` of ``stage``; raise :class:`BudgetExceeded` past a budget."""
        self.steps += steps
        if self.steps < self._next_check:
            return
        self._next_check = self.steps + self.CHECK_EVERY
        if self.steps > self.budgets.steps:
            raise BudgetExceeded("steps", self.budgets.steps, "", self._stage(stage))
        if time.perf_counter() > self.deadline:
            raise BudgetExceeded("seconds", self.budgets.seconds, "", self._stage(stage))

    @staticmethod
    def _stage(stage: str) -> str:
        return f"compiling the rules for the engine ({stage})"


class EvaluationError(EngineError):
    """``is/2`` or a comparison met something that is not a number."""


class NotHornError(EngineError):
    """A goal calls a predicate outside the pure Horn part of the program."""

    def __init__(self, key: str, origin: Origin, kind: str = "goal") -> None:
        what = "a query of the world" if kind == "query" else f"a planning {kind}"
        hint = "posplan query runs Horn goals; the planner runs the rest"
        if kind == "goal":
            what = "a goal that plans or queries the world"
        elif kind == "query":
            hint = "the world answers it when planning; posplan query has Horn rules only"
        super().__init__(
            f"{origin}: `{key}` is not part of the pure Horn program ({what}), so the "
            "engine cannot run it",
            hint,
        )
        self.key = key


def goal_text(key: str, args: tuple) -> str:
    """A call as text, shortened for messages."""
    from posplan.compiler.writer import term_text

    name = key.rsplit("/", 1)[0]
    if not args:
        return term_text(name)
    return term_text(Struct(name, tuple(resolve(a) for a in args)), max_chars=200)
