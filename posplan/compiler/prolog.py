"""The pure Horn part of a program as Prolog text (DESIGN.md §5), for SWI-Prolog.

A predicate is pure when every clause of it uses only other pure predicates, unification,
arithmetic, comparisons and negation as failure: no world queries, no planning literals.
Clauses are written predicate by predicate in the order the planner tries them, in
canonical (functional) notation so no operator table is needed to read them back, by the one
term writer (:mod:`posplan.compiler.writer`), every atom but the plain words quoted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from posplan.compiler.terms import Struct, Term, Var
from posplan.compiler.writer import prolog_atom, term_text

if TYPE_CHECKING:
    from posplan.compiler.program import Clause, Program


def export_text(t: Term, names: tuple[str, ...]) -> str:
    """``t`` as the export writes it (:func:`posplan.compiler.writer.term_text`, portable):
    ``names`` gives the clause's variable names.
    """
    return term_text(t, names=names, portable=True)


def clause_text(clause: Clause) -> str:
    names = _export_names(clause)
    head = export_text(clause.head, names)
    if not clause.body:
        return head + "."
    goals = []
    for lit in clause.body:
        text = export_text(lit.term, names)
        goals.append(f"\\+ {text}" if lit.negated else text)
    return f"{head} :-\n    " + ",\n    ".join(goals) + "."


def _export_names(clause: Clause) -> tuple[str, ...]:
    """Source names, except that a variable occurring once is written `_`, so that Prolog
    does not warn about singletons (auxiliary clauses can have them).
    """
    counts: dict[int, int] = {}
    stack: list[Term] = [clause.head, *(lit.term for lit in clause.body)]
    while stack:
        t = stack.pop()
        if isinstance(t, Var):
            counts[t.slot] = counts.get(t.slot, 0) + 1
        elif isinstance(t, Struct):
            stack.extend(t.args)
    return tuple("_" if counts.get(i, 0) < 2 else n for i, n in enumerate(clause.var_names))


def pure_predicates(program: Program) -> set[str]:
    """Keys of the predicates in the pure Horn part (a greatest fixpoint)."""
    keys = {c.key for c in program.clauses if not c.key.startswith("achieve:")}
    pure = {k for k in keys if all(program.clauses[i].pure for i in program.index[k].clauses)}
    called: dict[str, set[str]] = {}
    for c in program.clauses:
        deps = called.setdefault(c.key, set())
        for lit in c.body:
            if lit.kind == "goal" and isinstance(lit.term, (Struct, str)):
                deps.add(_key(lit.term))
    changed = True
    while changed:
        changed = False
        for k in list(pure):
            # A dynamic predicate with no clauses is simply empty in Prolog too; one with
            # impure clauses makes its callers impure like any other.
            if any(
                d not in pure and (d in keys or d not in program.dynamic) for d in called.get(k, ())
            ):
                pure.discard(k)
                changed = True
    return pure


def _key(term: Term) -> str:
    if isinstance(term, Struct):
        return f"{term.name}/{len(term.args)}"
    return f"{term}/0"


def program_to_prolog(program: Program) -> str:
    """The pure Horn part of ``program`` as Prolog source text."""
    out = ["% The pure Horn part of a posplan program.", ""]
    pure = pure_predicates(program)
    for ind in sorted(program.dynamic):
        name, arity = ind.rsplit("/", 1)
        out.append(f":- dynamic({prolog_atom(name, portable=True)}/{arity}).")
    if program.dynamic:
        out.append("")
    for key, entry in program.index.items():
        if key not in pure:
            continue
        for i in entry.clauses:
            out.append(clause_text(program.clauses[i]))
        out.append("")
    return "\n".join(out)
