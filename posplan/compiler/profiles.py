"""Agent profiles change comfort costs (paper §2.2 rule 6 and §4: a ``weak-waist`` agent
avoids bending), and so the order in which alternatives for the same goal are tried.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from posplan.errors import UsageError

if TYPE_CHECKING:
    from posplan.compiler.program import Program


def apply_profiles(program: Program, names: tuple[str, ...]) -> Program:
    """``program`` with each named profile's adjustments applied in order: ``+ n`` and
    ``- n`` change a cost, ``= n`` sets it, for the rules named or tagged by the target.
    """
    unknown = [n for n in names if n not in program.profiles]
    if unknown:
        known = ", ".join(sorted(program.profiles)) or "none"
        raise UsageError(f"unknown profile `{unknown[0]}` (profiles defined: {known})")
    clauses = []
    for clause in program.clauses:
        cost = clause.comfort
        for name in names:
            for adj in program.profiles[name].adjustments:
                if adj.target == clause.name or adj.target in clause.tags:
                    if adj.op == "+":
                        cost += adj.amount
                    elif adj.op == "-":
                        cost -= adj.amount
                    else:
                        cost = adj.amount
        clauses.append(clause if cost == clause.comfort else replace(clause, comfort=cost))
    return program.evolve(clauses=tuple(clauses), profile_names=program.profile_names + names)
