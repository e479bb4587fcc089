"""Building AST nodes by hand for the parser tests (spans left out: equality ignores them)."""

from __future__ import annotations

from posplan.dsl import ast
from posplan.dsl.ast import Atom as A
from posplan.dsl.ast import Clause
from posplan.dsl.parser import parse_text


def C(functor: str, *args: ast.Term) -> ast.Compound:
    return ast.Compound(functor, args)


def L(*items: ast.Term, tail: ast.Term | None = None) -> ast.ListTerm:
    return ast.ListTerm(items, tail)


def P(owner: ast.Term, part: ast.Term) -> ast.PartPath:
    return ast.PartPath(owner, part)


def T(term: ast.Term, type_name: str) -> ast.Typed:
    return ast.Typed(term, A(type_name))


def items(text: str) -> tuple[ast.Item, ...]:
    return parse_text(text, "t.rules").items


def one(text: str) -> ast.Item:
    (item,) = items(text)
    return item


def body(text: str) -> tuple[ast.Literal, ...]:
    """The body of the single clause ``h :- <text>.``."""
    clause = one(f"h :- {text}.")
    assert isinstance(clause, Clause)
    return clause.body


def term(text: str) -> ast.Term:
    """The single argument of the fact ``t(<text>).``."""
    clause = one(f"t({text}).")
    assert isinstance(clause, Clause) and isinstance(clause.head, ast.Compound)
    (arg,) = clause.head.args
    return arg


def at(node) -> tuple[int, int]:
    return node.span.line, node.span.column
