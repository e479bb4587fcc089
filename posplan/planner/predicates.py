"""The generated code of whole predicates (paper §3.1: goal reduction is resolution):
each a generator function that counts its step, checks the budgets, dispatches on its first
argument and runs its clauses in comfort order (see :mod:`posplan.planner.codegen` for
the code of one clause).
"""

from __future__ import annotations

from posplan.compiler.program import Clause
from posplan.compiler.terms import Str, Struct, Term, term_key
from posplan.planner.codegen import INLINE_KEYS, ClauseCompiler, Emitter, same_constant


def first_key(clause: Clause) -> str | None:
    head = clause.head
    if isinstance(head, Struct) and head.args:
        return term_key(head.args[0])
    return None


def dispatch_test(x: str, key: str, em: Emitter, sample: Term) -> str:
    """The condition that dereferenced first argument ``x`` has index key ``key``."""
    if isinstance(sample, Struct):
        n = len(sample.args) + 1
        return f"type({x}) is tuple and len({x}) == {n} and {x}[0] == {sample.name!r}"
    if isinstance(sample, Str):
        return f"type({x}) is Str and {x} == {em.const(sample)}"
    return same_constant(x, sample, em.const(sample))


def clause_block(
    em: Emitter,
    names: dict[str, str],
    clause: Clause,
    indent: int,
    args: list[str],
    first_derefed: str | None,
    known: bool = False,
) -> None:
    """One clause: ``while True:`` around head matching (failure breaks out) and body."""
    cc = ClauseCompiler(em, names, clause, args)
    em.clause_lines.append((len(em.lines) + 1, clause.id))
    em.add(indent, "while True:")
    head = clause.head
    if isinstance(head, Struct):
        for i, pat in enumerate(head.args):
            if i == 0 and first_derefed is not None:
                cc.match(indent + 1, first_derefed, pat, derefed=True, known=known)
            else:
                cc.match(indent + 1, args[i], pat)
    cc.body(indent + 1, clause.body)
    em.add(indent + 1, "break")


def clause_sequence(
    em: Emitter,
    names: dict[str, str],
    clauses: list[Clause],
    indent: int,
    args: list[str],
    first_derefed: str | None,
    known: bool = False,
) -> None:
    """The clauses in order, each after undoing the bindings of the one before."""
    if not clauses:
        em.add(indent, "pass")
    if len(clauses) > 1:  # only alternatives need to know where their bindings start
        em.add(indent, "mark = len(TR)")
    for n, clause in enumerate(clauses):
        if n:
            em.add(indent, "while len(TR) > mark: TR.pop().val = None")
        clause_block(em, names, clause, indent, args, first_derefed, known)


def predicate_source(
    em: Emitter, names: dict[str, str], key: str, arity: int, clauses: list[Clause]
) -> None:
    """The generator function for predicate ``key``: budgets, dispatch, clauses."""
    fname = names[key]
    args = [f"a{i}" for i in range(arity)]
    params = ", ".join([*args, "d"])
    tup = "(" + "".join(f"{a}, " for a in args) + ")"
    em.add(0, f"def {fname}({params}):")
    em.clause_lines.append((len(em.lines), -1))  # before any clause: the head's call
    em.add(1, "global STEPS")
    em.add(1, "STEPS += 1")
    em.add(1, f"if STEPS > LIMIT or d > MAXDEPTH: tick({key!r}, {tup}, d)")
    # No try/except here: it would cost a fifth of the speed. An error's frames are read
    # back from its traceback instead (see Engine._attach_frames).
    keys: dict[str, Term] = {}
    for c in clauses:
        k = first_key(c)
        if k is not None and k not in keys:
            keys[k] = c.head.args[0]  # type: ignore[union-attr]
    if not arity or not keys or len(clauses) == 1:
        clause_sequence(em, names, clauses, 1, args, None)
    elif len(keys) <= INLINE_KEYS:
        em.add(1, "x0 = a0")
        em.add(1, "while type(x0) is Ref and x0.val is not None: x0 = x0.val")
        em.add(1, "if type(x0) is Ref:")
        clause_sequence(em, names, clauses, 2, args, "x0")
        for k, sample in keys.items():
            em.add(1, f"elif {dispatch_test('x0', k, em, sample)}:")
            own = [c for c in clauses if first_key(c) in (k, None)]
            clause_sequence(em, names, own, 2, args, "x0", known=True)
        em.add(1, "else:")
        clause_sequence(em, names, [c for c in clauses if first_key(c) is None], 2, args, "x0")
    else:
        table_dispatch(em, fname, clauses, args)
    # A generator even when no clause can yield (every one ends in `fail`).
    em.add(1, "return")
    em.add(1, "yield")
    em.add(0, "")


def table_dispatch(em: Emitter, fname: str, clauses: list[Clause], args: list[str]) -> None:
    """Many distinct first arguments (a table of facts): one function per clause, chosen
    through a dict from the first argument's key (built by the engine, see
    :func:`dispatch_key`), so a call costs O(1) whatever the table's size.
    """
    em.add(1, "mark = len(TR)")
    em.add(1, "x0 = a0")
    em.add(1, "while type(x0) is Ref and x0.val is not None: x0 = x0.val")
    em.add(1, f"if type(x0) is Ref: cands = {fname}_ALL")
    em.add(1, f"elif type(x0) is tuple: cands = {fname}_BY.get((x0[0], len(x0)), {fname}_VAR)")
    em.add(1, f"else: cands = {fname}_BY.get((type(x0), x0), {fname}_VAR)")
    em.add(1, "for c in cands:")
    em.add(2, f"yield from c({', '.join([*args, 'd'])})")
    em.add(2, "while len(TR) > mark: TR.pop().val = None")


def clause_function(
    em: Emitter, names: dict[str, str], fname: str, clause: Clause, arity: int
) -> str:
    """A clause of a table-dispatched predicate as a generator of its own."""
    args = [f"a{i}" for i in range(arity)]
    cname = f"{fname}_c{clause.id}"
    em.add(0, f"def {cname}({', '.join([*args, 'd'])}):")
    clause_block(em, names, clause, 1, args, None)
    em.add(1, "return")
    em.add(1, "yield")
    em.add(0, "")
    return cname


def dispatch_key(sample: Term) -> tuple[object, object]:
    """The dict key :func:`table_dispatch` computes for a first argument like ``sample``."""
    if isinstance(sample, Struct):
        return (sample.name, len(sample.args) + 1)
    return (type(sample), sample)
