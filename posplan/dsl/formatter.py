"""``posplan fmt``: a rule file in canonical layout, comments kept.

Canonical layout: one item after another, a blank line kept where the source had one;
a rule or declaration with a body puts each literal on its own line, indented four spaces,
unless the whole clause fits in :data:`WIDTH` columns; operators spaced, commas followed by
a space, atoms quoted only where they must be. Formatting is idempotent, and the formatted
text parses to the same AST (spans aside).
"""

from __future__ import annotations

import re

from posplan.dsl import ast
from posplan.dsl.parser import parse_source_with_comments
from posplan.dsl.source import Source

WIDTH = 100
_PLAIN = re.compile(r"[a-z][A-Za-z0-9_]*(?:-[a-z][A-Za-z0-9_]*)*\Z")
# Binary operators: precedence (lower binds tighter) and whether they associate right.
_BINARY = {"+": 500, "-": 500, "*": 400, "/": 400, "//": 400, "mod": 400, "rem": 400,
           "**": 200, "^": 200}  # fmt: skip
_RIGHT = {"**", "^"}
_COMPARE = {"=", "\\=", "==", "\\==", "is", "<", "=<", ">", ">=", "=:=", "=\\=",
            "@<", "@>", "@=<", "@>="}  # fmt: skip


def quote(name: str) -> str:
    if name == "[]" or _PLAIN.match(name):
        return name
    return "'" + name.replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n") + "'"


def _string(value: str) -> str:
    escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return '"' + escaped.replace("\t", "\\t") + '"'


def _prec(t: ast.Term) -> int:
    if isinstance(t, ast.Compound):
        if len(t.args) == 2 and t.functor in _BINARY:
            return _BINARY[t.functor]
        if len(t.args) == 1 and t.functor in ("-", "+"):
            return 100
    if isinstance(t, ast.Number) and t.value < 0:
        return 100
    return 0


def term(t: ast.Term) -> str:
    """``t`` as canonical source text."""
    if isinstance(t, ast.Var):
        return t.name
    if isinstance(t, ast.Atom):
        return quote(t.name)
    if isinstance(t, ast.Number):
        return repr(t.value)
    if isinstance(t, ast.String):
        return _string(t.value)
    if isinstance(t, ast.PartPath):
        return f"{term(t.owner)}.{term(t.part)}"
    if isinstance(t, ast.Typed):
        return f"{term(t.term)}: {term(t.type)}"
    if isinstance(t, ast.ListTerm):
        inner = ", ".join(_arg(i) for i in t.items)
        return f"[{inner} | {_arg(t.tail)}]" if t.tail is not None else f"[{inner}]"
    if isinstance(t, ast.Compound):
        return _compound(t)
    raise TypeError(f"not a term: {t!r}")


def _arg(t: ast.Term) -> str:
    # Comparisons and conjunctions inside arguments need their brackets.
    if isinstance(t, ast.Compound) and len(t.args) == 2 and t.functor in _COMPARE | {","}:
        return f"({_inner(t)})"
    return term(t)


def _inner(t: ast.Term) -> str:
    if isinstance(t, ast.Compound) and len(t.args) == 2 and t.functor == ",":
        return f"{_inner(t.args[0])}, {_inner(t.args[1])}"
    if isinstance(t, ast.Compound) and len(t.args) == 2 and t.functor in _COMPARE:
        return f"{term(t.args[0])} {t.functor} {term(t.args[1])}"
    return term(t)


def _compound(t: ast.Compound) -> str:
    f, args = t.functor, t.args
    if len(args) == 2 and f in _BINARY:
        p = _BINARY[f]
        left, right = args
        lp, rp = _prec(left), _prec(right)
        if f in _RIGHT:
            ls = f"({term(left)})" if lp >= p or lp == 100 and False else _operand(left, p, True)
            rs = f"({term(right)})" if rp > p else term(right)
        else:
            ls = f"({term(left)})" if lp > p else term(left)
            rs = f"({term(right)})" if rp >= p and rp != 100 else term(right)
        return f"{ls} {f} {rs}"
    if len(args) == 1 and f in ("-", "+"):
        operand = args[0]
        if _prec(operand) not in (0,) or isinstance(operand, ast.Compound) and _prec(operand):
            return f"{f}({term(operand)})"
        # `- 1` is the term -(1); `-1` would read back as a number.
        sep = " " if isinstance(operand, ast.Number) else ""
        return f"{f}{sep}{term(operand)}"
    if len(args) == 2 and f in _COMPARE | {","}:
        return f"({_inner(t)})"
    return f"{quote(f)}(" + ", ".join(_arg(a) for a in args) + ")"


def _operand(t: ast.Term, p: int, left: bool) -> str:
    # The left operand of `**` is a unary term in the grammar: wrap anything looser.
    if isinstance(t, ast.Compound) and len(t.args) == 2 and t.functor in _BINARY:
        return f"({term(t)})"
    return term(t)


def literal(lit: ast.Literal) -> str:
    if isinstance(lit, ast.Call):
        return term(lit.term)
    if isinstance(lit, ast.Query):
        if lit.prolog:
            return f"\\+ {_inner(lit.term)}" if _is_cmp(lit.term) else f"\\+ {_arg(lit.term)}"
        return ("?not " if lit.negated else "?") + term(lit.term)
    if isinstance(lit, ast.Comparison):
        return f"{_side(lit.left)} {lit.op} {_side(lit.right)}"
    if isinstance(lit, ast.Property):
        value = lit.value
        text = term(value)
        if _prec(value) or isinstance(value, ast.Compound) and value.functor in _COMPARE:
            text = f"({text})"
        if lit.conditions:
            text += " if " + " and ".join(literal(c) for c in lit.conditions)
        return f"{lit.key} {text}"
    raise TypeError(f"not a literal: {lit!r}")


def _is_cmp(t: ast.Term) -> bool:
    return isinstance(t, ast.Compound) and len(t.args) == 2 and t.functor in _COMPARE


def _side(t: ast.Term) -> str:
    return f"({_inner(t)})" if _is_cmp(t) else term(t)


def _meta(meta: tuple[ast.MetaItem, ...]) -> str:
    if not meta:
        return ""
    return " [" + ", ".join(f"{m.key} = {_arg(m.value)}" for m in meta) + "]"


def _layout(opening: str, body: list[str], closing: str | None, one_line_sep: str) -> str:
    """``opening`` then the body literals, then ``=> closing``, on one line if it fits."""
    tail = f" => {closing}" if closing is not None else ""
    flat = opening + one_line_sep + ", ".join(body) + tail + "."
    if len(flat) <= WIDTH and "\n" not in flat:
        return flat
    lines = [opening.rstrip()] if opening.strip() else []
    for i, text in enumerate(body):
        comma = "," if i < len(body) - 1 else ""
        lines.append("    " + text + comma)
    if closing is not None:
        lines.append("    => " + closing)
    return "\n".join(lines) + "."


def item(it: ast.Item) -> str:
    """One item (clause, declaration or directive) in canonical layout."""
    if isinstance(it, ast.Directive):
        return _layout(":-", [literal(b) for b in it.body], None, " ")
    if isinstance(it, ast.Declaration):
        head = f"{it.keyword} {term(it.subject)}{_meta(it.meta)}"
        if not it.body:
            return head + "."
        closing = term(it.head) if it.head is not None else None
        return _layout(head + ":", [literal(b) for b in it.body], closing, " ")
    body = [literal(b) for b in it.body]
    if it.style == "fact":
        return term(it.head) + "."
    if it.style == "prolog":
        return _layout(term(it.head) + " :-", body, None, " ")
    if it.style == "rule":
        return _layout(f"rule {quote(it.name)}{_meta(it.meta)}:", body, term(it.head), " ")
    text = _layout("", body, term(it.head), "")
    return text.replace(" => ", f" {it.arrow} ").replace("    => ", f"{it.arrow} ")


def format_source(source: Source) -> str:
    """The canonical text of ``source``; raises SourceError if it does not parse."""
    tree, comments = parse_source_with_comments(source)
    out: list[str] = []
    pending = sorted(comments)
    last_line = 0
    for it in tree.items:
        lead = [c for c in pending if c[0] < it.span.line]
        pending = [c for c in pending if c[0] >= it.span.line]
        first = lead[0][0] if lead else it.span.line
        if out and first > last_line + 1:
            out.append("")
        out.extend(text for _, _, text in lead)
        inner = [c for c in pending if c[0] <= it.span.end_line]
        pending = [c for c in pending if c[0] > it.span.end_line]
        text = item(it)
        if inner:
            # Comments written inside a clause are kept, placed just before it.
            text = "\n".join(c[2] for c in inner) + "\n" + text
        out.append(text)
        last_line = it.span.end_line
    if pending:
        if out and pending[0][0] > last_line + 1:
            out.append("")
        out.extend(text for _, _, text in pending)
    return "\n".join(out) + "\n" if out else ""
