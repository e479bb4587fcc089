"""Lowering AST terms into compiled terms, numbering each clause's variables into slots."""

from __future__ import annotations

from posplan.compiler.terms import NIL, PART, Str, Struct, Term, Var, make_list
from posplan.dsl import ast


class ClauseScope:
    """The variables of one clause: names to slots, and where each name occurs.

    ``_`` is anonymous: every occurrence is a fresh slot. ``swaps`` maps an AST compound (by
    identity) to the argument order the compiler decided on (see ``checks.swapped_args``).
    """

    def __init__(self) -> None:
        self.slots: dict[str, int] = {}
        self.names: list[str] = []
        self.swaps: dict[int, tuple[int, ...]] = {}

    def slot(self, name: str) -> Var:
        if name == "_":
            self.names.append("_")
            return Var(len(self.names) - 1)
        slot = self.slots.get(name)
        if slot is None:
            slot = self.slots[name] = len(self.names)
            self.names.append(name)
        return Var(slot)

    def term(self, node: ast.Term) -> Term:
        """The compiled form of ``node``; part paths become ``'$part'(Owner, Part)``."""
        if isinstance(node, ast.Var):
            return self.slot(node.name)
        if isinstance(node, ast.Atom):
            return node.name
        if isinstance(node, ast.Number):
            return node.value
        if isinstance(node, ast.String):
            return Str(node.value)
        if isinstance(node, ast.Compound):
            args = node.args
            order = self.swaps.get(id(node))
            if order is not None:
                args = tuple(args[i] for i in order)
            return Struct(node.functor, tuple(self.term(a) for a in args))
        if isinstance(node, ast.ListTerm):
            tail = self.term(node.tail) if node.tail is not None else NIL
            return make_list([self.term(i) for i in node.items], tail)
        if isinstance(node, ast.PartPath):
            return Struct(PART, (self.term(node.owner), self.term(node.part)))
        if isinstance(node, ast.Typed):
            # Declarations read types themselves; elsewhere `X: t` is the term ':'(X, t).
            return Struct(":", (self.term(node.term), self.term(node.type)))
        raise TypeError(f"not a term: {node!r}")


def walk(node: ast.Term):
    """Every subterm of ``node``, parents before children."""
    stack = [node]
    while stack:
        t = stack.pop()
        yield t
        if isinstance(t, ast.Compound):
            stack.extend(reversed(t.args))
        elif isinstance(t, ast.ListTerm):
            if t.tail is not None:
                stack.append(t.tail)
            stack.extend(reversed(t.items))
        elif isinstance(t, ast.PartPath):
            stack.append(t.part)
            stack.append(t.owner)
        elif isinstance(t, ast.Typed):
            stack.append(t.type)
            stack.append(t.term)


def literal_terms(lit: ast.Literal):
    """The terms directly inside a body literal."""
    if isinstance(lit, (ast.Call, ast.Query)):
        return (lit.term,)
    if isinstance(lit, ast.Comparison):
        return (lit.left, lit.right)
    if isinstance(lit, ast.Property):
        out = [lit.value]
        for cond in lit.conditions:
            out.extend(literal_terms(cond))
        return tuple(out)
    return ()
