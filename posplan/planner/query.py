"""Compiling a goal typed on the command line (or passed by a program embedding the
engine) against an already compiled program (paper §2.3: a query is a body of literals).

The goal is compiled by the real compiler, as the body of a clause in a small text of its
own in which every predicate of the program is declared ``dynamic``: names and arities are
checked, literals classified and conjunctions under negation split off, exactly as in a rule
file, and the diagnostics point into the goal itself (``<goal>:1:7``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from posplan.compiler.compile import check_rules
from posplan.compiler.program import Clause, Origin, Program
from posplan.compiler.terms import Struct, Var
from posplan.dsl.parser import parse_text
from posplan.errors import Diagnostic, SourceError
from posplan.planner.writer import quote_atom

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
    # The program's predicates, and the relations it declares, so that a goal using one
    # compiles and the engine can say why it cannot run it.
    relations = {k for k, sig in program.signatures.items() if sig.kind == "relation"}
    known = sorted(
        {*program.index, *program.dynamic, *relations} - {k for k in program.index if ":" in k}
    )
    decls = "".join(
        f":- dynamic {quote_atom(k.rsplit('/', 1)[0])}/{k.rsplit('/', 1)[1]}.\n" for k in known
    )
    # The full stop on a line of its own: a comment at the end of the goal stays one.
    source = f"{_PREFIX}{goal}\n.\nno prelude.\n{decls}"
    result = check_rules(texts=[(GOAL_PATH, source)], use_cache=False)
    errors = [d for d in result.diagnostics if d.severity == "error"]
    if errors or result.program is None:
        raise SourceError([_relocate(d, goal) for d in errors or result.diagnostics])
    compiled = result.program
    items = parse_text(f"{_PREFIX}{goal}\n.\n", GOAL_PATH).items
    if len(items) != 1:  # `X = a. p(X)`: a full stop ended the goal, the rest is a clause
        raise SourceError([_diagnostic(
            "goal-full-stop", "a goal is one conjunction, ended by at most one full stop",
            goal, 1, "join the goals with `,`",
        )])  # fmt: skip
    compiled = compiled.evolve(clauses=tuple(_one_line_up(c) for c in compiled.clauses))
    main = next(c for c in compiled.clauses if c.key == f"{_HEAD}/0")
    head = Struct(_HEAD, tuple(Var(i) for i in range(main.nvars)))
    clause = replace(main, head=head, key=f"{_HEAD}/{main.nvars}")
    aux = tuple(c for c in compiled.clauses if c.key.startswith("$"))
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


def _diagnostic(code: str, message: str, goal: str, column: int, hint: str) -> Diagnostic:
    return Diagnostic("error", code, message, GOAL_PATH, 1, column, 1, goal, hint)
