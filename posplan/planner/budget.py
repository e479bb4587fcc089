"""A planning budget used up (DESIGN.md §6: "a step budget, a depth budget and a time
budget, each with a clear error that names the goal being reduced").

Running out of a budget means no plan was found within it, not that the input is bad: a
:class:`BudgetSpent` exits 1 (DESIGN.md §10), and the pipeline that plans a task file turns it
into an explanation that says how to raise the budget.
"""

from __future__ import annotations

from posplan.planner.state import PlanningError

#: What each budget counts, for messages.
UNITS = {"steps": "steps", "depth": "levels of the goal tree", "seconds": "s"}


class BudgetSpent(PlanningError):
    """The search used up a budget (``kind``: ``steps``, ``depth`` or ``seconds``, of
    ``limit``) before it found a plan. ``budget`` says which in words; ``goal`` is the goal
    being reduced when it ran out.
    """

    exit_code = 1

    def __init__(self, message: str, kind: str, limit: float, budget: str, goal: str) -> None:
        super().__init__(message)
        self.kind, self.limit, self.budget, self.goal = kind, limit, budget, goal
