"""The positioner interface (paper §3.2; DESIGN.md §7; STYLE.md habits 2 and 7).

A positioner ("body positioner" in the paper) receives a
:class:`~posplan.solvers.problem.PlacementProblem` and returns a
:class:`~posplan.solvers.placement.Placement`: the posture with each goal's and constraint's
residual, or the best posture found with the names of what it could not meet. It never raises
for an unsatisfiable problem (that is an answer, and the planner backtracks on it); it raises
:class:`~posplan.errors.PosplanError` only for input it cannot use. Backends are registered by
name (:mod:`posplan.solvers.registry`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

from posplan.solvers.placement import Placement
from posplan.solvers.problem import PlacementProblem


class Positioner(ABC):
    """A backend. Subclasses set ``key`` (the registry name) and ``description``, and may
    override :meth:`unavailable` to say why they cannot run here (a missing optional
    dependency).
    """

    key: ClassVar[str]
    description: ClassVar[str]

    @classmethod
    def unavailable(cls) -> str | None:
        """Why this backend cannot run on this machine, or ``None`` when it can."""
        return None

    @abstractmethod
    def solve(self, problem: PlacementProblem) -> Placement:
        """A posture for ``problem`` (see the module docstring for the contract)."""
