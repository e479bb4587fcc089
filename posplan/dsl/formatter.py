"""``posplan fmt``: a rule file in canonical layout, comments kept.

Items follow one another, with one blank line wherever the source had any (between items,
comment blocks, or both). A clause or declaration stays on one line if it fits in
:data:`WIDTH` columns, else each body literal takes a line, indented four spaces, so that the
paper's rules (§2.3, Tables 3-4) read as printed there; a term still too long breaks after the
commas of its arguments, aligned after the bracket. Operators are spaced and bracketed only
where the grammar needs it, atoms quoted only where they must be. A comment before an item or
after its full stop stays there; one inside an item moves before it. The output depends only
on the syntax tree and the comments: formatting is idempotent, and the text parses to the same
tree (spans aside).
"""

from __future__ import annotations

import itertools
import re
from typing import Union

from posplan.dsl import ast
from posplan.dsl.parser import parse_source_with_comments
from posplan.dsl.source import Source
from posplan.dsl.spelling import ATOM_PATTERN, KEYWORDS, atom_text, number_text, quoted
from posplan.errors import SourceError

WIDTH = 100
INDENT = 4
_ATOM_MOD = re.compile(ATOM_PATTERN + " (?:mod|rem) ")
# Binary operators and their precedence (a higher number binds more loosely), as in the
# grammar: `+ -` over `* / // mod rem` over the right-associative `** ^`, over unary signs.
_BINARY = (
    dict.fromkeys(("+", "-"), 500)
    | dict.fromkeys(("*", "/", "//", "mod", "rem"), 400)
    | dict.fromkeys(("**", "^"), 200)
)
_RIGHT = frozenset({"**", "^"})
_COMMA = frozenset({","})
_UNARY = 100
_COMPARE = frozenset(
    {"=", "\\=", "==", "\\==", "is", "<", "=<", ">", ">=", "=:=", "=\\=", "@<", "@>", "@=<", "@>="}
)

# A term's written form is a sequence of fixed text and subterms.
Piece = Union[str, ast.Term]  # noqa: UP007 - ast.Term is itself a union


def _operands(t: ast.Term) -> bool:
    # `'-'(X: t)` parses, but a typed argument cannot stand beside an operator.
    return isinstance(t, ast.Compound) and not any(isinstance(a, ast.Typed) for a in t.args)


def _prec(t: ast.Term) -> int:
    if not _operands(t):
        return 0
    if len(t.args) == 2:  # type: ignore[union-attr]
        return _BINARY.get(t.functor, 0)  # type: ignore[union-attr]
    return _UNARY if len(t.args) == 1 and t.functor in ("-", "+") else 0  # type: ignore


def _is_op(t: ast.Term, ops: frozenset[str]) -> bool:
    return _operands(t) and len(t.args) == 2 and t.functor in ops  # type: ignore[union-attr]


def _inner(t: ast.Term) -> list[Piece]:
    # Inside `( , )` and after `\+` a comparison needs no brackets of its own.
    return [t.args[0], f" {t.functor} ", t.args[1]] if _is_op(t, _COMPARE) else [t]


def _conjunction(t: ast.Term) -> list[Piece]:
    # `(a, b, c)` is `','(a, ','(b, c))`; a conjunction on the left keeps its brackets.
    pieces: list[Piece] = ["("]
    while _is_op(t, _COMMA):
        left, t = t.args
        pieces += [*([left] if _is_op(left, _COMMA) else _inner(left)), ", "]
    return pieces + _inner(t) + [")"]


def _operator(t: ast.Compound) -> list[Piece]:
    f, args = t.functor, t.args
    if len(args) == 1:
        (x,) = args
        if _prec(x) > _UNARY:
            return [f + "(", x, ")"]
        text = term(x)
        # `- 1` is the term -(1); `-1` would read back as a number.
        sep = " " if text[0] in "-+" or (f == "-" and text[0].isdigit()) else ""
        return [f + sep, x]
    p, (left, right) = _BINARY[f], args
    if f in _RIGHT:  # `unary ** power`: the left operand must be a unary term
        wrap_left, wrap_right = _prec(left) > _UNARY, _prec(right) > p
    else:  # left-associative
        wrap_left, wrap_right = _prec(left) > p, _prec(right) >= p
    lhs: list[Piece] = ["(", left, ")"] if wrap_left else [left]
    rhs: list[Piece] = ["(", right, ")"] if wrap_right else [right]
    return [*lhs, f" {f} ", *rhs]


def _structure(t: ast.Term, plain: bool = False) -> tuple | None:
    """How ``t`` is written: ``("seq", pieces)``, ``("args", opening, parts, closing)`` with
    parts ``(prefix, term)``, or None for a single token. ``plain`` writes even an operator
    in functor notation, as a declaration's subject must be: `function '+'(A, B)`.
    """
    if isinstance(t, ast.Typed):
        return ("seq", [t.term, ": ", t.type])
    if isinstance(t, ast.ListTerm):
        tail = [("| ", t.tail)] if t.tail is not None else []
        return ("args", "[", [("", x) for x in t.items] + tail, "]")
    if isinstance(t, ast.Compound) and not plain:
        if _prec(t):
            return ("seq", _operator(t))
        if _is_op(t, _COMMA):
            return ("seq", _conjunction(t))
        if _is_op(t, _COMPARE):
            return ("seq", ["(", *_inner(t), ")"])
    if isinstance(t, ast.Compound):
        return ("args", atom_text(t.functor, functor=True) + "(", [("", a) for a in t.args], ")")
    return None


def _token(t: ast.Term) -> str:
    if isinstance(t, ast.Var):
        return t.name
    if isinstance(t, ast.Atom):
        return atom_text(t.name)
    if isinstance(t, ast.Number):  # the parser refuses infinities, so every number reads back
        return number_text(t.value)
    if isinstance(t, ast.String):
        return quoted(t.value, '"')
    if isinstance(t, ast.PartPath):
        return f"{t.owner.name}.{t.part.name}"  # the grammar takes bare words only here
    raise TypeError(f"not a term: {t!r}")


def _flat(pieces: list[Piece]) -> str:
    return "".join(p if isinstance(p, str) else term(p) for p in pieces)


def term(t: ast.Term, plain: bool = False) -> str:
    """``t`` as canonical one-line source text, valid wherever an expression may stand."""
    s = _structure(t, plain)
    if s is None:
        return _token(t)
    if s[0] == "seq":
        return _flat(s[1])
    _, opening, parts, closing = s
    texts = [
        ("" if i == 0 else " " if p == "| " else ", ") + p + term(x)
        for i, (p, x) in enumerate(parts)
    ]
    return opening + "".join(texts) + closing


# --- layout over lines -------------------------------------------------------------------


def _column(col: int, text: str) -> int:
    """The column after ``text`` written from column ``col``."""
    return col + len(text) if "\n" not in text else len(text) - text.rfind("\n") - 1


def _indent(indent: int, text: str) -> int:
    """The indentation of the line that ``text`` ends on, if it began a new one."""
    last = text[text.rfind("\n") + 1 :]
    return len(last) - len(last.lstrip(" ")) if "\n" in text else indent


def _lay(t: ast.Term, col: int, trail: int, indent: int, plain: bool = False) -> str:
    """``t`` written from column ``col`` (on a line indented ``indent``) with ``trail``
    characters to follow it; broken over lines only if its one-line text does not fit.
    """
    flat = term(t, plain)
    s = _structure(t, plain)
    if col + len(flat) + trail <= WIDTH or s is None:
        return flat
    if s[0] == "seq":
        return _seq(s[1], col, trail, indent)
    return _wrap(s[1], s[2], s[3], col, trail, indent)


def _seq(pieces: list[Piece], col: int, trail: int, indent: int) -> str:
    out = ""
    for i, p in enumerate(pieces):
        if isinstance(p, str):
            out += p
            continue
        rest = pieces[i + 1 :]  # the fixed text up to the next term must fit too
        fixed = list(itertools.takewhile(lambda q: isinstance(q, str), rest))
        follow = sum(map(len, fixed)) + (trail if len(fixed) == len(rest) else 0)
        out += _lay(p, _column(col, out), follow, _indent(indent, out))
    return out


def _wrap(opening: str, parts: list, closing: str, col: int, trail: int, indent: int) -> str:
    """Bracketed parts, filled onto lines: a part that does not fit where it would go starts
    a new line, aligned with the first part, or, if it fits nowhere, breaks in place.
    """
    flats = [prefix + term(x) for prefix, x in parts]
    start = col + len(opening)
    out = opening
    if start > WIDTH // 2 and any(start + len(f) + 1 > WIDTH for f in flats):
        # Aligned after a bracket far to the right the parts would not fit: hang them.
        start = indent + INDENT
        out += "\n" + " " * start
        indent = start
    cur = start
    for i, ((prefix, x), flat) in enumerate(zip(parts, flats)):
        last = i == len(parts) - 1
        comma = not last and parts[i + 1][0] != "| "
        after = len(closing) + trail if last else int(comma)
        if i and cur + 1 + len(flat) + after <= WIDTH:
            out, cur = out + " " + flat, cur + 1 + len(flat)
        else:
            at = start
            if i and start + len(flat) + after > WIDTH and cur < WIDTH // 2:
                at = cur + 1  # fits on no line: break it where it stands
                out += " "
            elif i:
                out += "\n" + " " * start
                indent = start
            text = prefix + _lay(x, at + len(prefix), after, indent)
            out, cur, indent = out + text, _column(at, text), _indent(indent, text)
        if comma:
            out, cur = out + ",", cur + 1
    return out + closing


# --- literals and items ------------------------------------------------------------------


def _lead_word(t: ast.Term) -> bool:
    # `not.x` after `?`, or `mod.x` after a property key, would read as a keyword.
    while isinstance(t, ast.Compound) and _prec(t) > _UNARY:
        t = t.args[0]
    return isinstance(t, ast.PartPath) and getattr(t.owner, "name", "") in KEYWORDS


def _first(t: ast.Term) -> list[Piece]:
    # Where a word may follow a word (`part pelvis`, `duration 1.0`), the lexer reads the
    # `mod` of `a mod b` as an atom: a literal or head that begins so is bracketed.
    return ["(", t, ")"] if _ATOM_MOD.match(term(t)) else [t]


def _head(t: ast.Term, col: int, trail: int, indent: int = 0) -> str:
    return _seq(_first(t), col, trail, indent)


def _literal(lit: ast.Literal) -> list[Piece]:
    if isinstance(lit, ast.Call):
        return _first(lit.term)
    if isinstance(lit, ast.Query):
        if lit.prolog:
            return ["\\+ ", *_inner(lit.term)]
        if lit.negated:
            return ["?not ", lit.term]
        return ["?(", lit.term, ")"] if _lead_word(lit.term) else ["?", lit.term]
    if isinstance(lit, ast.Comparison):
        return [*_first(lit.left), f" {lit.op} ", lit.right]
    if isinstance(lit, ast.Property):
        # The value is a primary in the grammar: `duration (-1)`, `value (A + B)`.
        v = lit.value
        simple = not _prec(v) and not term(v).startswith("-") and not _lead_word(v)
        pieces: list[Piece] = [lit.key + " ", v] if simple else [lit.key + " (", v, ")"]
        for i, cond in enumerate(lit.conditions):
            pieces += [" and " if i else " if ", *_literal(cond)]
        return pieces
    raise TypeError(f"not a literal: {lit!r}")


def literal(lit: ast.Literal) -> str:
    """A body literal as canonical one-line text."""
    return _flat(_literal(lit))


def _opening(keyword: str, subject: ast.Term, meta: tuple[ast.MetaItem, ...], end: str) -> str:
    """``keyword subject [meta]`` and ``end``; the metadata moves to its own line if need be."""
    parts = [(f"{m.key} = ", m.value) for m in meta]
    meta_text = " [" + ", ".join(p + term(v) for p, v in parts) + "]" if meta else ""
    flat = f"{keyword} {term(subject, True)}{meta_text}{end}"
    if len(flat) <= WIDTH:
        return flat
    head = f"{keyword} " + _lay(subject, len(keyword) + 1, 0 if meta else len(end), 0, True)
    if not meta:
        return head + end
    return head + "\n" + " " * INDENT + _wrap("[", parts, "]", INDENT, len(end), INDENT) + end


def _lines(body: tuple[ast.Literal, ...], last_end: str, first: int = INDENT) -> list[str]:
    """Each literal on its own line; the first from column ``first``, the rest indented."""
    out = []
    for i, lit in enumerate(body):
        col = first if i == 0 else INDENT
        end = "," if i < len(body) - 1 else last_end
        out.append(" " * col + _seq(_literal(lit), col, len(end), col) + end)
    return out


def _with_body(opening: str, body: tuple[ast.Literal, ...], arrow: str, head: ast.Term | None):
    """``opening`` then the body and ``arrow head``: on one line if it fits, else one literal
    a line. Without an opening (a paper rule) the first literal keeps column 0.
    """
    lits = ", ".join(literal(b) for b in body)
    tail = f" {arrow} {_flat(_first(head))}" if head is not None else ""
    flat = f"{opening} {lits}{tail}." if opening else f"{lits}{tail}."
    if "\n" not in flat and len(flat) <= WIDTH:
        return flat
    lines = [opening, *_lines(body, "" if head else ".")] if opening else _lines(body, "", 0)
    if head is not None:
        lines.append(" " * INDENT + f"{arrow} " + _head(head, INDENT + len(arrow) + 1, 1, INDENT))
        lines[-1] += "."
    return "\n".join(lines)


def _indicator(t: ast.Term) -> str | None:
    """``name/arity`` as a directive writes it, if ``t`` is one."""
    if not _is_op(t, frozenset({"/"})):
        return None
    name, arity = t.args  # type: ignore[union-attr]
    if not isinstance(name, ast.Atom) or not isinstance(arity, ast.Number):
        return None
    if type(arity.value) is not int or arity.value < 0:
        return None
    # `[]` is quoted as a functor is, the keywords as atoms are: `'[]'/0`, `'not'/1`.
    functor = name.name == "[]"
    return f"{atom_text(name.name, functor)}/{arity.value}"


def _directive(it: ast.Directive) -> str:
    goal = it.body[0].term if len(it.body) == 1 and isinstance(it.body[0], ast.Call) else None
    if isinstance(goal, ast.Compound) and goal.functor in ("dynamic", "discontiguous"):
        specs = [_indicator(a) for a in goal.args]
        if all(specs):  # `:- dynamic p/1, q/2.`
            return f":- {goal.functor} " + ", ".join(specs) + "."  # type: ignore[arg-type]
    return _with_body(":-", it.body, "", None)


def item(it: ast.Item) -> str:
    """One item (clause, declaration or directive) in canonical layout."""
    if isinstance(it, ast.Directive):
        return _directive(it)
    if isinstance(it, ast.Declaration):
        if not it.body:
            return _opening(it.keyword, it.subject, it.meta, ".")
        return _with_body(_opening(it.keyword, it.subject, it.meta, ":"), it.body, "=>", it.head)
    if it.style == "fact":
        return _head(it.head, 0, 1) + "."
    if it.style == "rule":
        opening = _opening("rule", ast.Atom(it.name or ""), it.meta, ":")
        return _with_body(opening, it.body, "=>", it.head)
    if it.style == "prolog":
        return _with_body(_head(it.head, 0, 3) + " :-", it.body, "", None)
    return _with_body("", it.body, it.arrow, it.head)  # a paper rule: `b1, b2 => h.`


# --- comments and blank lines ------------------------------------------------------------


def format_source(source: Source) -> str:
    """The canonical text of ``source``; raises SourceError if it does not parse."""
    tree, comments = parse_source_with_comments(source)
    # (line, column, text, last line) of each comment, in source order.
    notes = sorted((ln, col, text, ln + text.count("\n")) for ln, col, text in comments)
    blocks: list[tuple[int, int, str]] = []  # (first source line, last source line, text)
    items = tree.items
    for n, it in enumerate(items):
        sp, nxt = it.span, items[n + 1].span if n + 1 < len(items) else None
        start, stop = (sp.line, sp.column), (sp.end_line, sp.end_column)
        upto = (nxt.line, nxt.column) if nxt else (float("inf"), 0)
        lead = [c for c in notes if c[:2] < start]
        inner = [c for c in notes if start <= c[:2] < stop]
        after = [c for c in notes if stop <= c[:2] < upto and c[0] == sp.end_line]
        notes = [c for c in notes if c not in lead + inner + after]
        blocks += [(c[0], c[3], c[2]) for c in lead]
        try:
            text = item(it) + ("  " + " ".join(c[2] for c in after) if after else "")
        except RecursionError:  # a term nested hundreds of levels deep
            raise SourceError(
                [
                    source.diagnostic(
                        "error", "too-deep", "this item nests terms too deeply to format", it.span
                    )
                ]
            ) from None
        text = "\n".join([*(c[2] for c in inner), text])  # inside comments go before it
        blocks.append((sp.line, max([sp.end_line, *(c[3] for c in after)]), text))
    blocks += [(c[0], c[3], c[2]) for c in notes]
    out: list[str] = []
    for i, (first, _, text) in enumerate(blocks):
        if i and first > blocks[i - 1][1] + 1:
            out.append("")  # the source had blank lines here: keep one
        out.append(text)
    return "".join(line + "\n" for line in out)
