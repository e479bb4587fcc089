"""Compiling a goal typed on the command line (or passed by a program embedding the
engine) against an already compiled program (paper §2.3: a query is a body of literals).

The goal is parsed on its own, as the body of one query clause, and refused unless it is
exactly that (a full stop inside it cannot start a declaration or an ``import``: nothing is
read or declared before the goal is known to be one goal). The clause is then compiled by
the real compiler against the program's own symbol table
(:func:`posplan.compiler.goal.compile_query`): names and arities are checked, literals
classified and conjunctions under negation split off, exactly as in a rule file, whatever
the predicates are called, and the diagnostics point into the goal itself (``<goal>:1:7``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from posplan.compiler.goal import compile_query
from posplan.compiler.program import Clause, Origin, Program
from posplan.compiler.terms import Struct, Var
from posplan.dsl import ast
from posplan.dsl.parser import parse_source
from posplan.dsl.source import Source
from posplan.errors import Diagnostic, SourceError

GOAL_PATH = "<goal>"
_HEAD = "posplan_goal"
# The head on a line of its own, so the goal's lines and columns are its own, one line down.
_PREFIX = f"{_HEAD} :-\n"


@dataclass(frozen=True)
class CompiledGoal:
    """A goal as a query clause (head ``posplan_goal(V0, ..., Vn)`` over all its
    variables) and the auxiliary clauses its negated conjunctions need.
    """

    clause: Clause
    aux: tuple[Clause, ...]
    text: str


def compile_goal(program: Program, text: str) -> CompiledGoal:
    """Compile goal ``text`` (``app(X, Y, [1])``, a conjunction, no final full stop
    needed) against ``program``; raise :class:`SourceError` if it is not a valid goal.
    """
    goal = text.strip()
    if goal.endswith(".") and not goal.endswith(".."):
        goal = goal[:-1].rstrip()
    if not goal:
        raise SourceError(
            [
                _diagnostic(
                    "empty-goal",
                    "the goal is empty",
                    goal,
                    1,
                    "write a goal such as `member(X, [1, 2])`",
                )
            ]
        )
    # The full stop on a line of its own: a comment at the end of the goal stays one.
    source = Source(GOAL_PATH, f"{_PREFIX}{goal}\n.\n")
    try:
        items = parse_source(source).items
    except SourceError as exc:
        raise SourceError([_relocate(d, goal) for d in exc.diagnostics]) from None
    item = items[0] if items else None
    if len(items) != 1 or not (isinstance(item, ast.Clause) and item.head == ast.Atom(_HEAD)):
        # `X = a. p(X)`: a full stop ended the goal, and the rest would be more items.
        end = item.span if item is not None else None
        line, column = (max(end.end_line - 1, 1), max(end.end_column - 1, 1)) if end else (1, 1)
        raise SourceError(
            [
                _diagnostic(
                    "goal-full-stop",
                    "a goal is one conjunction, ended by at most one full stop",
                    goal,
                    column,
                    "join the goals with `,`",
                    line,
                )
            ]
        )
    main, aux, diagnostics = compile_query(program, item, source)
    errors = [d for d in diagnostics if d.severity == "error"]
    if errors or main is None:
        raise SourceError([_relocate(d, goal) for d in errors or diagnostics])
    main, aux = _one_line_up(main), tuple(_one_line_up(c) for c in aux)
    head = Struct(_HEAD, tuple(Var(i) for i in range(main.nvars)))
    clause = replace(main, head=head, key=f"{_HEAD}/{main.nvars}")
    return CompiledGoal(clause, aux, goal)


def _one_line_up(clause: Clause) -> Clause:
    """The clause with its literals' origins moved to the goal's own lines."""
    body = tuple(
        replace(lit, origin=Origin(GOAL_PATH, max(lit.origin.line - 1, 1), lit.origin.column))
        for lit in clause.body
    )
    return replace(clause, body=body)


def _relocate(d: Diagnostic, goal: str) -> Diagnostic:
    """A diagnostic about the wrapped goal, moved to the goal's own lines (positions named
    in its message too, such as "the clause ends first, at 2:22").
    """
    lines = goal.split("\n")
    line = min(max(d.line - 1, 1), len(lines))
    message = re.sub(r"\b(\d+):(\d+)\b", lambda m: f"{max(int(m[1]) - 1, 1)}:{m[2]}", d.message)
    return replace(d, path=GOAL_PATH, line=line, message=message, source_line=lines[line - 1])


def _diagnostic(
    code: str, message: str, goal: str, column: int, hint: str, line: int = 1
) -> Diagnostic:
    """An error at ``line:column`` of the goal, shown under that line of it."""
    lines = goal.split("\n")
    line = min(line, len(lines))
    return Diagnostic("error", code, message, GOAL_PATH, line, column, 1, lines[line - 1], hint)
