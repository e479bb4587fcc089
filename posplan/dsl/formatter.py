"""``posplan fmt``: a rule file in canonical layout, comments kept.

Items follow one another, with one blank line wherever the source had any (between items,
comment blocks, or both). A clause or declaration stays on one line if it fits in
:data:`WIDTH` columns, else each body literal takes a line, indented four spaces, so that the
paper's rules (§2.3, Tables 3-4) read as printed there; a term still too long breaks after the
commas of its arguments, aligned after the bracket. Operators are spaced and bracketed only
where the grammar needs it, atoms quoted only where they must be. A comment before an item or
after its full stop stays there; one inside an item moves before it. The output depends only
on the syntax tree and the comments: formatting is idempotent, and the text parses to the same
tree (spans aside). Terms are laid out by :mod:`posplan.dsl.term_layout`; this module lays out
the items, literals and comments of a file.
"""

from __future__ import annotations

import re

from posplan.dsl import ast
from posplan.dsl.parser import parse_source_with_comments
from posplan.dsl.source import Source
from posplan.dsl.spelling import ATOM_PATTERN, KEYWORDS, atom_text
from posplan.dsl.term_layout import (
    INDENT,
    UNARY,
    WIDTH,
    Piece,
    inner,
    is_op,
    lay,
    pieces_text,
    precedence,
    seq,
    term,
    wrap,
)
from posplan.errors import SourceError

_ATOM_MOD = re.compile(ATOM_PATTERN + " (?:mod|rem) ")


# --- literals and items ------------------------------------------------------------------


def _lead_word(t: ast.Term) -> bool:
    # `not.x` after `?`, or `mod.x` after a property key, would read as a keyword.
    while isinstance(t, ast.Compound) and precedence(t) > UNARY:
        t = t.args[0]
    return isinstance(t, ast.PartPath) and getattr(t.owner, "name", "") in KEYWORDS


def _first(t: ast.Term) -> list[Piece]:
    # Where a word may follow a word (`part pelvis`, `duration 1.0`), the lexer reads the
    # `mod` of `a mod b` as an atom: a literal or head that begins so is bracketed.
    return ["(", t, ")"] if _ATOM_MOD.match(term(t)) else [t]


def _head(t: ast.Term, col: int, trail: int, indent: int = 0) -> str:
    return seq(_first(t), col, trail, indent)


def _literal(lit: ast.Literal) -> list[Piece]:
    if isinstance(lit, ast.Call):
        return _first(lit.term)
    if isinstance(lit, ast.Query):
        if lit.prolog:
            return ["\\+ ", *inner(lit.term)]
        if lit.negated:
            return ["?not ", lit.term]
        return ["?(", lit.term, ")"] if _lead_word(lit.term) else ["?", lit.term]
    if isinstance(lit, ast.Comparison):
        return [*_first(lit.left), f" {lit.op} ", lit.right]
    if isinstance(lit, ast.Property):
        # The value is a primary in the grammar: `duration (-1)`, `value (A + B)`.
        v = lit.value
        simple = not precedence(v) and not term(v).startswith("-") and not _lead_word(v)
        pieces: list[Piece] = [lit.key + " ", v] if simple else [lit.key + " (", v, ")"]
        for i, cond in enumerate(lit.conditions):
            pieces += [" and " if i else " if ", *_literal(cond)]
        return pieces
    raise TypeError(f"not a literal: {lit!r}")


def literal(lit: ast.Literal) -> str:
    """A body literal as canonical one-line text."""
    return pieces_text(_literal(lit))


def _opening(keyword: str, subject: ast.Term, meta: tuple[ast.MetaItem, ...], end: str) -> str:
    """``keyword subject [meta]`` and ``end``; the metadata moves to its own line if need be."""
    parts = [(f"{m.key} = ", m.value) for m in meta]
    meta_text = " [" + ", ".join(p + term(v) for p, v in parts) + "]" if meta else ""
    flat = f"{keyword} {term(subject, True)}{meta_text}{end}"
    if len(flat) <= WIDTH:
        return flat
    head = f"{keyword} " + lay(subject, len(keyword) + 1, 0 if meta else len(end), 0, True)
    if not meta:
        return head + end
    return head + "\n" + " " * INDENT + wrap("[", parts, "]", INDENT, len(end), INDENT) + end


def _lines(body: tuple[ast.Literal, ...], last_end: str, first: int = INDENT) -> list[str]:
    """Each literal on its own line; the first from column ``first``, the rest indented."""
    out = []
    for i, lit in enumerate(body):
        col = first if i == 0 else INDENT
        end = "," if i < len(body) - 1 else last_end
        out.append(" " * col + seq(_literal(lit), col, len(end), col) + end)
    return out


def _with_body(opening: str, body: tuple[ast.Literal, ...], arrow: str, head: ast.Term | None):
    """``opening`` then the body and ``arrow head``: on one line if it fits, else one literal
    a line. Without an opening (a paper rule) the first literal keeps column 0.
    """
    lits = ", ".join(literal(b) for b in body)
    tail = f" {arrow} {pieces_text(_first(head))}" if head is not None else ""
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
    if not is_op(t, frozenset({"/"})):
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
