"""Compiling one query clause against an already compiled program's own symbol table
(paper §2.3: a query is a body of literals; DESIGN.md §5: the Program carries every name).

A goal typed on the command line is parsed on its own and compiled here, against the names
the program defines and declares; it is never rendered back into rule text next to the
program's declarations, so any predicate name the language reads (``'é'``, ``'<>'``) can
be called, and nothing in the goal can add a declaration or an import.
"""

from __future__ import annotations

from posplan.compiler.clauses import compile_clause
from posplan.compiler.declarations import declare
from posplan.compiler.literals import BodyCompiler, head_key
from posplan.compiler.program import Clause, Program
from posplan.compiler.reporter import Reporter
from posplan.compiler.symbols import PrimitiveInfo, SymbolTable
from posplan.compiler.terms import indicator
from posplan.dsl import ast
from posplan.dsl.source import Source
from posplan.errors import Diagnostic


def symbol_table(program: Program) -> SymbolTable:
    """The names ``program`` knows, as the compiler's pass 1 would have collected them."""
    table = SymbolTable()
    table.signatures.update(program.signatures)
    table.parts.update(program.parts)
    for key, prim in program.primitives.items():
        fluents = {ind for e in prim.effects if (ind := indicator(e.fluent)) is not None}
        table.primitives[key] = PrimitiveInfo(prim.name, (), prim.origin, fluents)
    for clause in program.clauses:
        table.heads.setdefault(clause.key, clause.origin)
    for clause in program.deductions:
        table.deduction_heads.setdefault(clause.key, clause.origin)
    table.dynamic |= program.dynamic
    for key, task in program.tasks.items():
        table.tasks.setdefault(key, task.origin)
    return table


def compile_query(
    program: Program, clause: ast.Clause, source: Source
) -> tuple[Clause | None, tuple[Clause, ...], tuple[Diagnostic, ...]]:
    """``clause`` (parsed from ``source``) compiled against ``program``'s names: the
    clause (None if in error), the auxiliary clauses of its negated conjunctions (ids from
    1), and every diagnostic.
    """
    table = symbol_table(program)
    rep = Reporter()
    rep.source = source
    declare(clause, table, rep)
    body = BodyCompiler(table, rep)
    main = compile_clause(clause, 0, table, body)
    aux: list[Clause] = []
    while body.aux_clauses:
        head, lits = body.aux_clauses.pop(0)
        node = ast.Clause(head, lits, "prolog", arrow=":-", span=clause.span)
        table.heads.setdefault(head_key(head), rep.origin(clause.span))
        compiled = compile_clause(node, 1 + len(aux), table, body, style="auxiliary")
        if compiled is not None:
            aux.append(compiled)
    return main, tuple(aux), tuple(rep.diagnostics)
