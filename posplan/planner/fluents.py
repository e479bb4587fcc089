"""The fluents a plan changes (paper §3.1, Table 6: the effects of actions and the
deductions drawn from them), and those that hold of one value at a time.

A goal about a changed fluent that no rule achieves is a failure, not a constraint to defer;
a functional fluent (``positioned-at``) is replaced, not added to, when an action or a
deduction gives it a new value.
"""

from __future__ import annotations

from posplan.compiler.program import Program
from posplan.compiler.terms import Struct, Var, indicator, slots_of


def changed_fluents(program: Program) -> set[str]:
    """The ``name/arity`` of every fluent an action initiates or terminates, or a
    deduction concludes.
    """
    effects = {indicator(e.fluent) for p in program.primitives.values() for e in p.effects}
    return effects | {c.key for c in program.deductions}


def functional_fluents(program: Program) -> set[str]:
    """Fluents that hold of one value at a time: a primitive that initiates
    ``f(A, B, New)`` and terminates ``f(A, B, _Old)`` (the prelude's motions, for
    ``positioned-at``) says so; a deduction that concludes a new value then replaces the old.
    """
    out: set[str] = set()
    for prim in program.primitives.values():
        used = slots_of(prim.pattern)
        for end in prim.effects:
            fluent = end.fluent
            if end.kind != "terminates" or not isinstance(fluent, Struct) or not fluent.args:
                continue
            last = fluent.args[-1]
            if not isinstance(last, Var) or last.slot in used:
                continue
            for start in prim.effects:
                f = start.fluent
                same_place = isinstance(f, Struct) and f.name == fluent.name
                if start.kind == "initiates" and same_place and f.args[:-1] == fluent.args[:-1]:
                    out.add(indicator(fluent))
    return out
