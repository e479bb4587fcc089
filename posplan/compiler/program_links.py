"""What the fields of a compiled program say about each other, checked when it is read
(DESIGN.md §5; the fields themselves are checked by :mod:`posplan.compiler.program_schema`).

A program read from JSON must be one the compiler could have written: clause ``i`` has id
``i`` and the key of its head, the index is the one its clauses build, each table entry is
filed under its own indicator, and every body literal calls a name the program's symbol
table knows (paper §2.3: a goal, a condition, an action, a query or a constraint). Then the
engine, which looks predicates up by these names and ids, never meets one it did not make.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import TYPE_CHECKING

from posplan.compiler.json_fields import MAX_ARITY, shown
from posplan.compiler.program import Clause, Literal, Program, build_index, goal_key
from posplan.compiler.symbols import BUILTINS, PAPER_FORMS
from posplan.compiler.terms import Struct, Term, Var, indicator

if TYPE_CHECKING:
    from posplan.compiler.json_fields import FieldReader as Reader

_INDICATOR = re.compile(r"(?s)(.+)/(0|[1-9][0-9]{0,3})\Z")


def check_links(program: Program, reader: Reader) -> None:
    """Raise (through ``reader``) at the first field that disagrees with the others."""
    for table, clauses in (("clauses", program.clauses), ("deductions", program.deductions)):
        for i, clause in enumerate(clauses):
            if clause.id != i:
                reader.fail(f"{table}[{i}].id", f"clause {i} must have id {i}, not {clause.id}")
            key = goal_key(clause.head)
            if clause.key != key:
                reader.fail(
                    f"{table}[{i}].key", f"the head's key is {shown(key)}, not {shown(clause.key)}"
                )
    _check_index(program, reader)
    _check_tables(program, reader)
    for i, name in enumerate(program.profile_names):
        if name not in program.profiles:
            reader.fail(f"profile_names[{i}]", f"no profile {shown(name)} is defined")
    known, achievable = _symbols(program)
    for at, lit in _literals(program):
        _check_literal(lit, at, known, achievable, program, reader)


def _check_index(program: Program, reader: Reader) -> None:
    built = build_index(program.clauses)
    for key, entry in program.index.items():
        want = built.get(key)
        if want is None:
            reader.fail(f"index[{shown(key)}]", "no clause has this key")
        for name in ("clauses", "var_first"):
            if getattr(entry, name) != getattr(want, name):
                reader.fail(
                    f"index[{shown(key)}].{name}",
                    f"must be {list(getattr(want, name))} as the clauses give",
                )
        if dict(entry.by_first) != dict(want.by_first):
            reader.fail(f"index[{shown(key)}].by_first", "does not match the clauses")
    for key in built:
        if key not in program.index:
            reader.fail("index", f"has no entry for {shown(key)}, which clauses define")


def _check_tables(program: Program, reader: Reader) -> None:
    def same(at: str, want: str, key: str) -> None:
        if key != want:
            reader.fail(at, f"is filed under {shown(key)} but is {shown(want)}")

    for key, prim in program.primitives.items():
        same(f"primitives[{shown(key)}]", prim.indicator, key)
        if indicator(prim.pattern) != prim.indicator:
            reader.fail(f"primitives[{shown(key)}].pattern", f"must be a {shown(prim.name)} term")
    for key, sig in program.signatures.items():
        same(f"signatures[{shown(key)}]", sig.indicator, key)
    for key, prof in program.profiles.items():
        same(f"profiles[{shown(key)}]", prof.name, key)
    for key, task in program.tasks.items():
        want = indicator(task.pattern) or ""
        same(f"tasks[{shown(key)}]", want, key)
        if want.rsplit("/", 1)[0] != task.name:
            reader.fail(f"tasks[{shown(key)}].pattern", f"must be a {shown(task.name)} term")
    for key in sorted(program.dynamic):
        if not _INDICATOR.match(key) or int(key.rsplit("/", 1)[1]) > MAX_ARITY:
            reader.fail(
                "dynamic", f"{shown(key)} is not name/arity with an arity up to {MAX_ARITY}"
            )


def _symbols(program: Program) -> tuple[set[str], set[str]]:
    """The indicators a plain call may name, and those ``achieve`` may name."""
    fluents = {
        ind
        for prim in program.primitives.values()
        for e in prim.effects
        if (ind := indicator(e.fluent)) is not None
    }
    deduced = {c.key for c in program.deductions}
    heads = set(program.index)
    known = {k for k in heads if not k.startswith("achieve:")}
    known |= set(program.dynamic) | deduced | set(program.signatures) | fluents
    known |= BUILTINS | set(PAPER_FORMS)
    achievable = {k.split(":", 1)[1] for k in heads if k.startswith("achieve:")}
    achievable |= {k for k, s in program.signatures.items() if s.kind != "function"}
    achievable |= fluents | deduced
    return known, achievable


def _literals(program: Program) -> Iterator[tuple[str, Literal]]:
    def body(at: str, clause: Clause) -> Iterator[tuple[str, Literal]]:
        for j, lit in enumerate(clause.body):
            yield f"{at}.body[{j}]", lit

    for i, clause in enumerate(program.clauses):
        yield from body(f"clauses[{i}]", clause)
    for i, clause in enumerate(program.deductions):
        yield from body(f"deductions[{i}]", clause)
    for key, task in program.tasks.items():
        for j, lit in enumerate(task.body):
            yield f"tasks[{shown(key)}].body[{j}]", lit
    for key, prim in program.primitives.items():
        for j, effect in enumerate(prim.effects):
            for k, lit in enumerate(effect.conditions):
                yield f"primitives[{shown(key)}].effects[{j}].conditions[{k}]", lit


def _check_literal(
    lit: Literal,
    at: str,
    known: set[str],
    achievable: set[str],
    program: Program,
    reader: Reader,
) -> None:
    ind = indicator(lit.term)
    here = f"{at}.term"
    if lit.kind in ("builtin", "ordering"):
        if ind not in BUILTINS:
            reader.fail(
                here,
                f"a {lit.kind} literal must be a built-in such as `=`/2 or `<`/2, not {shown(ind)}",
            )
        return
    if ind not in known:
        reader.fail(here, f"calls {shown(ind)}, which the program neither defines nor declares")
    assert isinstance(lit.term, (str, Struct))
    if ind == "achieve/3":
        inner = _arg(lit.term, 1)
        goal = indicator(inner)
        if not isinstance(inner, Var) and goal not in achievable:
            reader.fail(
                f"{here}.args[1]",
                f"achieves {shown(goal)}, which no rule reduces and nothing declares",
            )
    elif ind == "happen/2":
        action = _arg(lit.term, 0)
        if not isinstance(action, Var) and indicator(action) not in program.primitives:
            reader.fail(f"{here}.args[0]", f"{shown(indicator(action))} is not a primitive")


def _arg(term: Term, i: int) -> Term:
    assert isinstance(term, Struct)
    return term.args[i]
