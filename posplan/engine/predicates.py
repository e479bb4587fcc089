"""The generated code of whole predicates (paper §3.1: goal reduction is resolution):
each a generator function that counts its step, checks the budgets, dispatches on its first
argument and runs its clauses in comfort order (see :mod:`posplan.engine.codegen` for
the code of one clause).

A predicate made of facts, or with many clauses, is a *table* instead
(:mod:`posplan.engine.fact_table`): its generator chooses rows through the table's indexes
and matches facts as data; only its rules, if it has any, are code, one function each.
Every name in the generated code is made here: ``p17`` for predicate number 17,
``p17_c3`` for its clause of id 3, ``t17`` for its table.
"""

from __future__ import annotations

from posplan.compiler.program import Clause
from posplan.compiler.terms import Str, Struct, Term, term_key
from posplan.engine.codegen import (
    INLINE_KEYS,
    ClauseCompiler,
    Emitter,
    function_number,
    number,
    same_constant,
)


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
    args = _header(em, fname, arity)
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
    else:  # many keys: `as_table` sends such predicates to `table_source`
        raise ValueError(f"{key}: {len(keys)} first-argument keys need a table")
    _footer(em)


def _header(em: Emitter, fname: str, arity: int) -> list[str]:
    """``def pN(a0, ..., d):``, its step counted and the budgets checked; the argument
    names returned.
    """
    args = [f"a{i}" for i in range(number(arity))]
    tup = "(" + "".join(f"{a}, " for a in args) + ")"
    em.add(0, f"def {fname}({', '.join([*args, 'd'])}):")
    em.clause_lines.append((len(em.lines), -1))  # before any clause: the head's call
    em.add(1, "global STEPS")
    em.add(1, "STEPS += 1")
    em.add(1, f"if STEPS > LIMIT or d > MAXDEPTH: tick({function_number(fname)}, {tup}, d)")
    # No try/except here: it would cost a fifth of the speed. An error's frames are read
    # back from its traceback instead (see Engine._attach_frames).
    return args


def _footer(em: Emitter) -> None:
    # A generator even when no clause can yield (every one ends in `fail`).
    em.add(1, "return")
    em.add(1, "yield")
    em.add(0, "")


def as_table(clauses: list[Clause], arity: int) -> bool:
    """Whether a predicate is stored as a table: when it is made of facts only, or has
    more facts or more distinct first arguments than an ``if`` chain is worth.
    """
    if not clauses:
        return False
    facts = sum(1 for c in clauses if not c.body)
    if facts == len(clauses):
        return True
    return facts > INLINE_KEYS or (
        arity > 0 and len({first_key(c) for c in clauses} - {None}) > INLINE_KEYS
    )


def table_source(em: Emitter, fname: str, arity: int, clauses: list[Clause]) -> None:
    """The generator of a table predicate ``fname``: the rows its table offers for the
    call, each fact matched by the table (data, not code), each rule run by its function
    (see :func:`clause_function`); each row after undoing the bindings of the one before.
    """
    args = _header(em, fname, arity)
    table = "t" + fname[1:]
    em.add(1, "mark = len(TR)")
    em.add(1, f"args = ({''.join(f'{a}, ' for a in args)})")
    em.add(1, f"for row in {table}.candidates(args):")
    if any(c.body for c in clauses):
        em.add(2, "if type(row) is not tuple:")
        em.add(3, f"yield from row({', '.join([*args, 'd'])})")
        em.add(2, "elif row[0]:")
    else:
        em.add(2, "if row[0]:")
    em.add(3, f"if {table}.match(row, args): yield")
    # A ground fact: its values unified with the arguments here, no call per row.
    ground = " and ".join(f"unify({a}, row[{i}])" for i, a in enumerate(args, 1)) or "True"
    em.add(2, f"elif {ground}:")
    em.add(3, "yield")
    em.add(2, "while len(TR) > mark: TR.pop().val = None")
    _footer(em)


def clause_function(
    em: Emitter, names: dict[str, str], fname: str, clause: Clause, arity: int
) -> str:
    """A rule of a table predicate as a generator of its own."""
    args = [f"a{i}" for i in range(number(arity))]
    cname = f"{fname}_c{number(clause.id)}"
    em.add(0, f"def {cname}({', '.join([*args, 'd'])}):")
    clause_block(em, names, clause, 1, args, None)
    em.add(1, "return")
    em.add(1, "yield")
    em.add(0, "")
    return cname
