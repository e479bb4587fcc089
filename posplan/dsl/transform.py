"""Lark parse → posplan AST, built inline while the LALR parser runs (no parse tree).

Each method is named after a rule or alias of ``grammar.lark`` and returns a frozen AST node
with its span. Shape errors that the grammar cannot express (an unknown declaration keyword,
a fact that is a comparison) are raised as :class:`ShapeError` and turned into diagnostics by
the parser, which knows the file.

Nodes are made by :func:`fast_constructor`: a 100,000-line file makes a million of them, and a
frozen dataclass's ``__init__`` sets each field through ``object.__setattr__``, which costs
about twice as much as writing the slots directly. The nodes are the same frozen dataclasses.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from lark import Token, Transformer

from posplan.dsl import ast
from posplan.dsl.ast import Span
from posplan.dsl.spelling import ESCAPES, UnknownEscape, unquoted

DECLARATION_KEYWORDS = (
    "rule",
    "deduction",
    "import",
    "no",
    "part",
    "relation",
    "constraint",
    "function",
    "primitive",
    "profile",
    "task",
)

# Python refuses to convert longer digit strings (sys.get_int_max_str_digits); say so first.
_MAX_DIGITS = 4000
_INF = float("inf")


def fast_constructor(cls: type) -> Any:
    """A function taking the same arguments as ``cls(...)`` (positional, with the same
    defaults) that builds the frozen, slotted dataclass ``cls`` by setting its slots through
    their descriptors. Falls back to ``cls`` itself for a class it cannot mirror.
    """
    fields = dataclasses.fields(cls)
    slots = getattr(cls, "__slots__", ())
    if hasattr(cls, "__post_init__") or any(
        f.name not in slots or not f.init or f.default_factory is not dataclasses.MISSING
        for f in fields
    ):
        return cls
    env: dict[str, Any] = {"_new": object.__new__, "_cls": cls}
    params = []
    for f in fields:
        env[f"_set_{f.name}"] = cls.__dict__[f.name].__set__
        if f.default is dataclasses.MISSING:
            params.append(f.name)
        else:
            env[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
    body = "".join(f"    _set_{f.name}(o, {f.name})\n" for f in fields)
    src = f"def make({', '.join(params)}):\n    o = _new(_cls)\n{body}    return o\n"
    exec(src, env)  # noqa: S102 - generated from the dataclass's own field list
    make = env["make"]
    make.__doc__ = f"Build a :class:`{cls.__qualname__}` (see :func:`fast_constructor`)."
    return make


_Span = fast_constructor(Span)
_Var = fast_constructor(ast.Var)
_Atom = fast_constructor(ast.Atom)
_Number = fast_constructor(ast.Number)
_String = fast_constructor(ast.String)
_Compound = fast_constructor(ast.Compound)
_ListTerm = fast_constructor(ast.ListTerm)
_PartPath = fast_constructor(ast.PartPath)
_Typed = fast_constructor(ast.Typed)
_Call = fast_constructor(ast.Call)
_Query = fast_constructor(ast.Query)
_Comparison = fast_constructor(ast.Comparison)
_Property = fast_constructor(ast.Property)
_MetaItem = fast_constructor(ast.MetaItem)
_Clause = fast_constructor(ast.Clause)
_Declaration = fast_constructor(ast.Declaration)
_Directive = fast_constructor(ast.Directive)


class ShapeError(Exception):
    """A parse that the grammar accepts but the language does not; carries where and why."""

    def __init__(self, message: str, span: Span, hint: str | None = None, code: str = "syntax"):
        super().__init__(message)
        self.message = message
        self.span = span
        self.hint = hint
        self.code = code


def token_span(tok: Token) -> Span:
    return _Span(tok.line, tok.column, tok.end_line, tok.end_column)


def span_of(node: Any) -> Span:
    return token_span(node) if isinstance(node, Token) else node.span


def join(first: Any, last: Any) -> Span:
    # The hot path of every node that spans children: read the two ends without building
    # the intermediate spans of tokens.
    if isinstance(first, Token):
        line, column = first.line, first.column
    else:
        a = first.span
        line, column = a.line, a.column
    if isinstance(last, Token):
        return _Span(line, column, last.end_line, last.end_column)
    b = last.span
    return _Span(line, column, b.end_line, b.end_column)


#: The escapes of :data:`~posplan.dsl.spelling.ESCAPES`, as the hint of an unknown escape
#: lists them: each letter after its backslash, the last after "and".
_ESCAPE_LIST = " ".join("\\" + letter for letter in list(ESCAPES)[:-1]) + (
    " and \\" + list(ESCAPES)[-1]
)


def _unquote(text: str, span: Span | None = None) -> str:
    """The text inside quotes (:func:`posplan.dsl.spelling.unquoted`); an unknown escape is
    an error at ``span``.
    """
    try:
        return unquoted(text)
    except UnknownEscape as exc:
        raise ShapeError(
            f"unknown escape `\\{exc.char}` in a quoted text",
            span or Span(0, 0, 0, 0),
            hint=f"the escapes are {_ESCAPE_LIST}; write \\\\ for a backslash",
            code="bad-escape",
        ) from None


class _DeclBody:
    __slots__ = ("literals", "head")

    def __init__(self, literals: tuple[ast.Literal, ...], head: ast.Term | None) -> None:
        self.literals = literals
        self.head = head


def _head_term(lit: Any, what: str) -> ast.Term:
    """The head of a clause must be a plain callable term."""
    if isinstance(lit, ast.Call) and isinstance(lit.term, (ast.Atom, ast.Compound)):
        return lit.term
    raise ShapeError(
        f"{what} must be an atom or a compound term such as `parent(tom, bob)`",
        lit.span,
        hint="a query (`?G`), a negation or a comparison can only appear in a rule body",
        code="bad-head",
    )


class ToAst(Transformer):
    """Builds :mod:`posplan.dsl.ast` nodes; used as Lark's inline transformer."""

    # --- items ---------------------------------------------------------------------------

    def start(self, items: list[Any]) -> tuple[ast.Item, ...]:
        return tuple(items)

    def fact(self, c: list[Any]) -> ast.Clause:
        head = _head_term(c[0], "a fact")
        return _Clause(head, (), "fact", None, (), "=>", join(c[0], c[1]))

    def prolog_rule(self, c: list[Any]) -> ast.Clause:
        head = _head_term(c[0], "the head of a rule")
        return _Clause(head, c[2], "prolog", None, (), ":-", join(c[0], c[3]))

    def paper_rule(self, c: list[Any]) -> ast.Clause:
        body, arrow, head_lit, end = c
        head = _head_term(head_lit, "the head of a rule")
        return _Clause(head, body, "paper", None, (), str(arrow), join(body[0], end))

    def declaration(self, c: list[Any]) -> ast.Item:
        keyword, subject = c[0], subject_node(c[1])
        meta: tuple[ast.MetaItem, ...] = ()
        body = _DeclBody((), None)
        for part in c[2:-1]:
            if isinstance(part, _DeclBody):
                body = part
            else:
                meta = part
        span = join(keyword, c[-1])
        word = str(keyword)
        if word not in DECLARATION_KEYWORDS:
            from posplan.errors import did_you_mean

            raise ShapeError(
                f"`{word}` does not begin a declaration",
                token_span(keyword),
                hint=did_you_mean(word, DECLARATION_KEYWORDS)
                or "declarations begin with one of: " + ", ".join(DECLARATION_KEYWORDS),
                code="unknown-declaration",
            )
        if word == "rule":
            if not isinstance(subject, ast.Atom):
                raise ShapeError(
                    "a rule's name must be a word such as `reach_far`",
                    span_of(subject),
                    code="bad-rule-name",
                )
            if body.head is None:
                raise ShapeError(
                    f"rule `{subject.name}` has no head: end its body with `=> head`",
                    join(keyword, subject),
                    hint="a named rule reads `rule name: conditions => goal.`",
                    code="missing-head",
                )
            for lit in body.literals:
                if isinstance(lit, ast.Property):
                    raise ShapeError(
                        f"`{lit.key} ...` is a declaration property, not a rule condition",
                        lit.span,
                        hint="write a call with parentheses, e.g. `holdat(F, T)`",
                        code="property-in-rule",
                    )
            return _Clause(body.head, body.literals, "rule", subject.name, meta, "=>", span)
        return _Declaration(word, subject, meta, body.literals, body.head, span)

    def prolog_declaration(self, c: list[Any]) -> ast.Directive:
        word = c[1]
        call = _Compound(str(word), tuple(c[2:-1]), join(word, c[-2]))
        return _Directive((_Call(call, call.span),), join(c[0], c[-1]))

    def directive(self, c: list[Any]) -> ast.Directive:
        return _Directive(c[1], join(c[0], c[-1]))

    def decl_body(self, c: list[Any]) -> _DeclBody:
        if len(c) >= 2 and isinstance(c[-2], Token) and c[-2].type == "IMPLIES":
            return _DeclBody(tuple(c[:-2]), _head_term(c[-1], "the head"))
        return _DeclBody(tuple(c), None)

    def conds(self, c: list[Any]) -> tuple[ast.Literal, ...]:
        return tuple(c)

    def meta(self, c: list[Any]) -> tuple[ast.MetaItem, ...]:
        return tuple(c[1:-1])

    def meta_item(self, c: list[Any]) -> ast.MetaItem:
        return _MetaItem(str(c[0]), c[2], join(c[0], c[2]))

    def indicator(self, c: list[Any]) -> ast.Compound:
        name = subject_node(c[0])
        arity = _Number(int(c[2]), token_span(c[2]))
        return _Compound("/", (name, arity), join(c[0], c[2]))

    # --- literals ------------------------------------------------------------------------

    def property(self, c: list[Any]) -> ast.Property:
        conditions = tuple(x for x in c[2:] if not isinstance(x, Token))
        return _Property(str(c[0]), c[1], conditions, join(c[0], c[-1]))

    def query(self, c: list[Any]) -> ast.Query:
        return _Query(c[1], False, False, join(c[0], c[1]))

    def neg_query(self, c: list[Any]) -> ast.Query:
        return _Query(c[2], True, False, join(c[0], c[2]))

    def naf(self, c: list[Any]) -> ast.Query:
        return _Query(c[1], True, True, join(c[0], c[1]))

    def comparison(self, c: list[Any]) -> ast.Comparison:
        return _Comparison(str(c[1]), c[0], c[2], join(c[0], c[2]))

    def call(self, c: list[Any]) -> ast.Call:
        term = c[0]
        return _Call(term, term.span)

    # --- terms ---------------------------------------------------------------------------

    def binop(self, c: list[Any]) -> ast.Compound:
        return _Compound(str(c[1]), (c[0], c[2]), join(c[0], c[2]))

    def comparison_term(self, c: list[Any]) -> ast.Compound:
        return _Compound(str(c[1]), (c[0], c[2]), join(c[0], c[2]))

    def negate(self, c: list[Any]) -> ast.Term:
        minus, operand = c
        # As in Prolog, `-1` is a number and `- 1` the term -(1).
        if (
            str(minus) == "-"
            and isinstance(operand, ast.Number)
            and operand.span.line == minus.end_line
            and operand.span.column == minus.end_column
        ):
            return _Number(-operand.value, join(minus, operand))
        return _Compound(str(minus), (operand,), join(minus, operand))

    def var(self, c: list[Token]) -> ast.Var:
        t = c[0]
        return _Var(str(t), _Span(t.line, t.column, t.end_line, t.end_column))

    def atom(self, c: list[Token]) -> ast.Atom:
        t = c[0]
        return _Atom(str(t), _Span(t.line, t.column, t.end_line, t.end_column))

    def qatom(self, c: list[Token]) -> ast.Atom:
        return _Atom(_unquote(str(c[0]), token_span(c[0])), token_span(c[0]))

    def integer(self, c: list[Token]) -> ast.Number:
        t = c[0]
        span = _Span(t.line, t.column, t.end_line, t.end_column)
        if len(t) > _MAX_DIGITS:
            raise ShapeError(
                f"this integer has {len(t)} digits; posplan reads at most {_MAX_DIGITS}",
                span,
                code="bad-number",
            )
        return _Number(int(t), span)

    def float(self, c: list[Token]) -> ast.Number:
        value = float(c[0])
        if value == _INF:
            raise ShapeError(
                f"`{c[0]}` is too large for a floating-point number (about 1.8e308 at most)",
                token_span(c[0]),
                code="bad-number",
            )
        return _Number(value, token_span(c[0]))

    def string(self, c: list[Token]) -> ast.String:
        return _String(_unquote(str(c[0]), token_span(c[0])), token_span(c[0]))

    def paren(self, c: list[Any]) -> ast.Term:
        items = c[1:-1]
        term = items[-1]
        for item in reversed(items[:-1]):
            term = _Compound(",", (item, term), join(item, term))
        return term

    def compound(self, c: list[Any]) -> ast.Compound:
        functor = str(c[0])
        if functor.startswith("'"):
            functor = _unquote(functor, token_span(c[0]))
        args = tuple(c[2:-1])
        return _Compound(functor, args, join(c[0], c[-1]))

    def typed(self, c: list[Any]) -> ast.Typed:
        return _Typed(c[0], c[1], join(c[0], c[1]))

    def empty_list(self, c: list[Token]) -> ast.Atom:
        return _Atom("[]", join(c[0], c[1]))

    def list(self, c: list[Any]) -> ast.ListTerm:
        tail = None
        items = c[1:-1]
        if len(items) >= 2 and isinstance(items[-2], Token) and items[-2].type == "BAR":
            tail = items[-1]
            items = items[:-2]
        return _ListTerm(tuple(items), tail, join(c[0], c[-1]))

    def path(self, c: list[Token]) -> ast.PartPath:
        owner_tok, _, part_tok = c
        owner = _name_node(owner_tok)
        part = _name_node(part_tok)
        return _PartPath(owner, part, join(owner_tok, part_tok))

    # Single-token subjects of declarations reach here as raw tokens.
    def __default_token__(self, token: Token) -> Token:
        return token


def _name_node(tok: Token) -> ast.Var | ast.Atom:
    if tok.type == "VAR":
        return _Var(str(tok), token_span(tok))
    return _Atom(str(tok), token_span(tok))


def subject_node(node: Any) -> ast.Term:
    """A declaration's subject as a term (the grammar may hand over a bare token)."""
    if not isinstance(node, Token):
        return node
    if node.type == "VAR":
        return _Var(str(node), token_span(node))
    if node.type == "STRING":
        return _String(_unquote(str(node), token_span(node)), token_span(node))
    if node.type == "QATOM":
        return _Atom(_unquote(str(node), token_span(node)), token_span(node))
    return _Atom(str(node), token_span(node))
