"""Long clause bodies, cut into segments the Python compiler accepts (paper §2.3: a rule
body may be as long as the author needs).

Each body goal becomes one nested loop of the generated code, and CPython allows only 20
nested loops and 100 levels of indentation. A body longer than :data:`SEGMENT` literals is
therefore cut: its first literals, then a call of an auxiliary predicate ``'$segN'`` whose
arguments are the variables the rest shares with what came before, and whose one clause is
the rest (cut again if still too long). Solutions and their order are unchanged.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import count

from posplan.compiler.program import Clause, Literal
from posplan.compiler.terms import Struct, Var, slots_of

#: Literals per segment: each adds at most one level of nesting, the head a few more.
SEGMENT = 12

#: Auxiliary clauses get ids far above any program's, so they never collide.
_ids = count(1 << 40)


def split_long_bodies(clauses: list[Clause], names: count) -> tuple[list[Clause], list[Clause]]:
    """``clauses`` with long bodies cut, and the auxiliary clauses that hold the rest."""
    out, aux = [], []
    for clause in clauses:
        first, extra = _split(clause, names)
        out.append(first)
        aux.extend(extra)
    return out, aux


def _split(clause: Clause, names: count) -> tuple[Clause, list[Clause]]:
    """The clause with its body cut after :data:`SEGMENT` literals, and the chain of
    auxiliary clauses holding the rest (a loop: bodies may be thousands of literals long).
    """
    first: Clause | None = None
    aux: list[Clause] = []
    while len(clause.body) > SEGMENT:
        keep, rest = clause.body[:SEGMENT], clause.body[SEGMENT:]
        before = slots_of(clause.head) | {v for lit in keep for v in slots_of(lit.term)}
        shared = sorted(before & {v for lit in rest for v in slots_of(lit.term)})
        name = f"$seg{next(names)}"
        call = Struct(name, tuple(Var(s) for s in shared)) if shared else name
        link = Literal("goal", call, False, rest[0].origin)
        cut = replace(clause, body=(*keep, link))
        if first is None:
            first = cut
        else:
            aux.append(cut)
        clause = replace(
            clause, id=next(_ids), key=f"{name}/{len(shared)}", head=call, body=rest, name=None
        )
    if first is None:
        return clause, []
    aux.append(clause)
    return first, aux
