"""A small constraint solver over finite domains (paper §3.2: "a domain-specific discrete
and rule-driven search"; this one is general and small, for discrete planning domains).

Constraints, as rule files write them (they are plug-in constraints, declared by
:func:`register`):

- ``fd-in(X, Lo, Hi)``: X is an integer from Lo to Hi; ``fd-member(X, [a, b, c])``: X is one
  of the listed values (tried in that order);
- ``fd-sum(X, Y, Z)``: X + Y = Z; ``fd-less(X, Y)``: X < Y; ``fd-differ(X, Y)``: X and Y are
  different; ``fd-eq(X, Y)``: the same.

The search binds variables in order of smallest remaining domain, tries values in domain
order, and checks every constraint whose variables are all bound (forward checking prunes
the domains of the rest), so a group is solved as a whole: a first choice that dooms a later
constraint is undone within the solver, not by the planner.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from posplan.compiler.terms import Struct, Term, Var, list_items
from posplan.planner.solver import ConstraintGroup, Solution, Unsatisfiable, variables_of
from posplan.plugins import PluginSpec, register_plugin

if TYPE_CHECKING:
    from posplan.planner.simulated_world import SimulatedWorld

#: name -> (parameter count) of the constraints this solver understands.
CONSTRAINTS = {"fd-in": 3, "fd-member": 2, "fd-sum": 3, "fd-less": 2, "fd-differ": 2, "fd-eq": 2}


def register() -> None:
    """Declare the constraints to the compiler (idempotent)."""
    params = {
        "fd-in": (("X", "term"), ("Lo", "number"), ("Hi", "number")),
        "fd-member": (("X", "term"), ("Values", "term")),
        "fd-sum": (("X", "term"), ("Y", "term"), ("Z", "term")),
        "fd-less": (("X", "term"), ("Y", "term")),
        "fd-differ": (("X", "term"), ("Y", "term")),
        "fd-eq": (("X", "term"), ("Y", "term")),
    }
    from posplan.plugins import plugins

    for name, ps in params.items():
        if f"{name}/{len(ps)}" not in plugins:
            register_plugin(PluginSpec("constraint", name, ps, doc="finite-domain constraint"))


class FiniteDomainSolver:
    """Backtracking search with forward checking; candidates in domain order."""

    name = "finite-domain"

    def __init__(self) -> None:
        self.calls: list[ConstraintGroup] = []  # every group it was handed, for reports

    def accepts(self, group: ConstraintGroup) -> bool:
        return all(
            isinstance(c.term, Struct) and CONSTRAINTS.get(c.term.name) == len(c.term.args)
            for c in group.constraints
        )

    def solve(self, group: ConstraintGroup, world: SimulatedWorld) -> Iterator[Solution]:
        self.calls.append(group)
        terms = [c.term for c in group.constraints]
        domains = self._domains(terms, group)
        checks = [t for t in terms if t.name not in ("fd-in", "fd-member")]  # type: ignore[union-attr]
        found = False
        for solution in self._search(domains, checks, {}):
            found = True
            yield solution
        if not found:
            raise Unsatisfiable(f"no values satisfy {group} together")

    def _domains(self, terms: list[Term], group: ConstraintGroup) -> dict[int, list[Term]]:
        domains: dict[int, list[Term]] = {}
        for t in terms:
            assert isinstance(t, Struct)
            if t.name == "fd-in":
                var, lo, hi = t.args
                values: list[Term] = list(range(int(lo), int(hi) + 1))  # type: ignore[arg-type]
            elif t.name == "fd-member":
                var, items = t.args
                values = list_items(items)[0]
            else:
                continue
            if isinstance(var, Var):
                old = domains.get(var.slot)
                domains[var.slot] = values if old is None else [v for v in old if v in values]
            elif var not in values:
                domains[-1] = []  # a bound value outside its domain: no solution
        unbounded = set().union(*(variables_of(t) for t in terms)) - set(domains)
        if unbounded:
            names = ", ".join(group.variables[i] for i in sorted(unbounded))
            raise Unsatisfiable(f"{names} has no domain: add fd-in or fd-member for it")
        return domains

    def _search(
        self, domains: dict[int, list[Term]], checks: list[Term], bound: dict[int, Term]
    ) -> Iterator[Solution]:
        free = [v for v in domains if v not in bound and v >= 0]
        if domains.get(-1) == []:
            return
        if not bound and any(_holds(c, bound) is False for c in checks):
            return  # a constraint posed on values already known does not hold
        if not free:
            yield dict(bound)
            return
        var = min(free, key=lambda v: len(domains[v]))
        for value in domains[var]:
            bound[var] = value
            if all(_holds(c, bound) is not False for c in checks) and self._forward(
                domains, checks, bound
            ):
                yield from self._search(domains, checks, bound)
            del bound[var]

    def _forward(
        self, domains: dict[int, list[Term]], checks: list[Term], bound: dict[int, Term]
    ) -> bool:
        """Every unbound variable keeps a value consistent with each check that it is
        the last unbound variable of.
        """
        for var, values in domains.items():
            if var in bound or var < 0:
                continue
            own = [
                c
                for c in checks
                if var in variables_of(c) and variables_of(c) - set(bound) == {var}
            ]
            if own and not any(
                all(_holds(c, {**bound, var: v}) is not False for c in own) for v in values
            ):
                return False
        return True


def _value(t: Term, bound: dict[int, Term]) -> Term | None:
    if isinstance(t, Var):
        return bound.get(t.slot)
    return t


def _holds(c: Term, bound: dict[int, Term]) -> bool | None:
    """Whether check ``c`` holds under ``bound``; None while one of its variables is free."""
    assert isinstance(c, Struct)
    vals = [_value(a, bound) for a in c.args]
    if any(v is None for v in vals):
        return None
    if c.name == "fd-sum":
        return vals[0] + vals[1] == vals[2]  # type: ignore[operator]
    if c.name == "fd-less":
        return vals[0] < vals[1]  # type: ignore[operator]
    if c.name == "fd-differ":
        return vals[0] != vals[1]
    return vals[0] == vals[1]
