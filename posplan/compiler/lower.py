"""Lowering AST terms into compiled terms, numbering each clause's variables into slots.

These functions run for every term of every clause, several times per clause (the checks of
pass 2 each walk the terms), so they dispatch on the exact AST class first and build compiled
terms without going through the frozen dataclasses' ``__init__``; the results are the same.
"""

from __future__ import annotations

from posplan.compiler.terms import CONS, NIL, PART, Str, Struct, Term, Var
from posplan.dsl import ast
from posplan.dsl.transform import fast_constructor

_Struct = fast_constructor(Struct)
_Str = fast_constructor(Str)
_Var = fast_constructor(Var)
#: Compiled variables are plain values (``Var(3) == Var(3)``), so the common ones are shared.
_VARS = tuple(_Var(i) for i in range(256))
_LEAVES = frozenset({ast.Var, ast.Atom, ast.Number, ast.String})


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
        names = self.names
        if name == "_":
            slot = len(names)
            names.append("_")
        else:
            slot = self.slots.get(name)
            if slot is None:
                slot = self.slots[name] = len(names)
                names.append(name)
        return _VARS[slot] if slot < 256 else _Var(slot)

    def term(self, node: ast.Term) -> Term:
        """The compiled form of ``node``; part paths become ``'$part'(Owner, Part)``."""
        cls = node.__class__
        if cls is ast.Var:
            return self.slot(node.name)
        if cls is ast.Atom:
            return node.name
        if cls is ast.Compound:
            args = node.args
            if self.swaps:
                order = self.swaps.get(id(node))
                if order is not None:
                    args = tuple(args[i] for i in order)
            term = self.term
            return _Struct(node.functor, tuple([term(a) for a in args]))
        if cls is ast.Number:
            return node.value
        if cls is ast.PartPath:
            return _Struct(PART, (self.term(node.owner), self.term(node.part)))
        if cls is ast.ListTerm:
            result = self.term(node.tail) if node.tail is not None else NIL
            items = [self.term(i) for i in node.items]
            for item in reversed(items):
                result = _Struct(CONS, (item, result))
            return result
        return self._other(node)

    def _other(self, node: ast.Term) -> Term:
        """The rarer node classes, and subclasses of any of them (by ``isinstance``)."""
        if isinstance(node, ast.Var):
            return self.slot(node.name)
        if isinstance(node, ast.Atom):
            return node.name
        if isinstance(node, ast.Number):
            return node.value
        if isinstance(node, ast.String):
            return _Str(node.value)
        if isinstance(node, ast.Compound):
            args = node.args
            order = self.swaps.get(id(node))
            if order is not None:
                args = tuple(args[i] for i in order)
            return _Struct(node.functor, tuple(self.term(a) for a in args))
        if isinstance(node, ast.ListTerm):
            result = self.term(node.tail) if node.tail is not None else NIL
            for item in reversed([self.term(i) for i in node.items]):
                result = _Struct(CONS, (item, result))
            return result
        if isinstance(node, ast.PartPath):
            return _Struct(PART, (self.term(node.owner), self.term(node.part)))
        if isinstance(node, ast.Typed):
            # Declarations read types themselves; elsewhere `X: t` is the term ':'(X, t).
            return Struct(":", (self.term(node.term), self.term(node.type)))
        raise TypeError(f"not a term: {node!r}")


def walk(node: ast.Term) -> list[ast.Term]:
    """Every subterm of ``node``, parents before children, left to right (as a list)."""
    cls = node.__class__
    if cls in _LEAVES:
        return [node]
    out = [node]
    try:
        _subterms(node, cls, out)
    except RecursionError:  # a term nested deeper than the interpreter's stack
        return _walk_iteratively(node)
    return out


def _children(node: ast.Term, cls: type) -> tuple[ast.Term, ...]:
    if cls is ast.Compound:
        return node.args
    if cls is ast.PartPath:
        return (node.owner, node.part)
    if cls is ast.ListTerm:
        return node.items if node.tail is None else (*node.items, node.tail)
    if cls is ast.Typed:
        return (node.term, node.type)
    if isinstance(node, ast.Compound):
        return node.args
    if isinstance(node, ast.ListTerm):
        return node.items if node.tail is None else (*node.items, node.tail)
    if isinstance(node, ast.PartPath):
        return (node.owner, node.part)
    if isinstance(node, ast.Typed):
        return (node.term, node.type)
    return ()


def _subterms(node: ast.Term, cls: type, out: list[ast.Term]) -> None:
    for child in _children(node, cls):
        out.append(child)
        c = child.__class__
        if c not in _LEAVES:
            _subterms(child, c, out)


def _walk_iteratively(node: ast.Term) -> list[ast.Term]:
    out: list[ast.Term] = []
    stack = [node]
    while stack:
        t = stack.pop()
        out.append(t)
        stack.extend(reversed(_children(t, t.__class__)))
    return out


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
