"""A term of a rule file as canonical text: on one line, or broken over lines where it does
not fit in :data:`WIDTH` columns (``posplan fmt``, :mod:`posplan.dsl.formatter`).

Operators are spaced and bracketed only where the grammar needs it (its precedences below),
atoms quoted only where they must be (:mod:`posplan.dsl.spelling`). A term too long for its
line breaks after the commas of its arguments, aligned after the bracket, or hung four
columns in when the bracket is far to the right. Columns are 0-based.
"""

from __future__ import annotations

import itertools
from typing import Union

from posplan.dsl import ast
from posplan.dsl.spelling import atom_text, number_text, quoted

#: The columns a line of formatted text may fill, and the indentation of a body literal.
WIDTH = 100
INDENT = 4
# Binary operators and their precedence (a higher number binds more loosely), as in the
# grammar: `+ -` over `* / // mod rem` over the right-associative `** ^`, over unary signs.
_BINARY = (
    dict.fromkeys(("+", "-"), 500)
    | dict.fromkeys(("*", "/", "//", "mod", "rem"), 400)
    | dict.fromkeys(("**", "^"), 200)
)
_RIGHT = frozenset({"**", "^"})
_COMMA = frozenset({","})
#: The precedence of a unary sign: it binds more tightly than every binary operator.
UNARY = 100
_COMPARE = frozenset(
    {"=", "\\=", "==", "\\==", "is", "<", "=<", ">", ">=", "=:=", "=\\=", "@<", "@>", "@=<", "@>="}
)

# A term's written form is a sequence of fixed text and subterms.
Piece = Union[str, ast.Term]  # noqa: UP007 - ast.Term is itself a union


def _operands(t: ast.Term) -> bool:
    # `'-'(X: t)` parses, but a typed argument cannot stand beside an operator.
    return isinstance(t, ast.Compound) and not any(isinstance(a, ast.Typed) for a in t.args)


def precedence(t: ast.Term) -> int:
    """The precedence of ``t`` written as an operator (see :data:`_BINARY`); 0 if it is not."""
    if not _operands(t):
        return 0
    if len(t.args) == 2:  # type: ignore[union-attr]
        return _BINARY.get(t.functor, 0)  # type: ignore[union-attr]
    return UNARY if len(t.args) == 1 and t.functor in ("-", "+") else 0  # type: ignore


def is_op(t: ast.Term, ops: frozenset[str]) -> bool:
    """Whether ``t`` is written as one of the binary operators ``ops``."""
    return _operands(t) and len(t.args) == 2 and t.functor in ops  # type: ignore[union-attr]


def inner(t: ast.Term) -> list[Piece]:
    """``t`` where a comparison stands unbracketed: inside ``( , )`` and after ``\\+``."""
    # Inside `( , )` and after `\+` a comparison needs no brackets of its own.
    return [t.args[0], f" {t.functor} ", t.args[1]] if is_op(t, _COMPARE) else [t]


def _conjunction(t: ast.Term) -> list[Piece]:
    # `(a, b, c)` is `','(a, ','(b, c))`; a conjunction on the left keeps its brackets.
    pieces: list[Piece] = ["("]
    while is_op(t, _COMMA):
        left, t = t.args
        pieces += [*([left] if is_op(left, _COMMA) else inner(left)), ", "]
    return pieces + inner(t) + [")"]


def _operator(t: ast.Compound) -> list[Piece]:
    f, args = t.functor, t.args
    if len(args) == 1:
        (x,) = args
        if precedence(x) > UNARY:
            return [f + "(", x, ")"]
        text = term(x)
        # `- 1` is the term -(1); `-1` would read back as a number.
        sep = " " if text[0] in "-+" or (f == "-" and text[0].isdigit()) else ""
        return [f + sep, x]
    p, (left, right) = _BINARY[f], args
    if f in _RIGHT:  # `unary ** power`: the left operand must be a unary term
        wrap_left, wrap_right = precedence(left) > UNARY, precedence(right) > p
    else:  # left-associative
        wrap_left, wrap_right = precedence(left) > p, precedence(right) >= p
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
        if precedence(t):
            return ("seq", _operator(t))
        if is_op(t, _COMMA):
            return ("seq", _conjunction(t))
        if is_op(t, _COMPARE):
            return ("seq", ["(", *inner(t), ")"])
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


def pieces_text(pieces: list[Piece]) -> str:
    """The pieces written on one line."""
    return "".join(p if isinstance(p, str) else term(p) for p in pieces)


def term(t: ast.Term, plain: bool = False) -> str:
    """``t`` as canonical one-line source text, valid wherever an expression may stand."""
    s = _structure(t, plain)
    if s is None:
        return _token(t)
    if s[0] == "seq":
        return pieces_text(s[1])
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


def lay(t: ast.Term, col: int, trail: int, indent: int, plain: bool = False) -> str:
    """``t`` written from column ``col`` (on a line indented ``indent``) with ``trail``
    characters to follow it; broken over lines only if its one-line text does not fit.
    """
    flat = term(t, plain)
    s = _structure(t, plain)
    if col + len(flat) + trail <= WIDTH or s is None:
        return flat
    if s[0] == "seq":
        return seq(s[1], col, trail, indent)
    return wrap(s[1], s[2], s[3], col, trail, indent)


def seq(pieces: list[Piece], col: int, trail: int, indent: int) -> str:
    """The pieces written from column ``col``, each term laid out where it falls (see
    :func:`lay`), with ``trail`` characters to follow the last.
    """
    out = ""
    for i, p in enumerate(pieces):
        if isinstance(p, str):
            out += p
            continue
        rest = pieces[i + 1 :]  # the fixed text up to the next term must fit too
        fixed = list(itertools.takewhile(lambda q: isinstance(q, str), rest))
        follow = sum(map(len, fixed)) + (trail if len(fixed) == len(rest) else 0)
        out += lay(p, _column(col, out), follow, _indent(indent, out))
    return out


def wrap(opening: str, parts: list, closing: str, col: int, trail: int, indent: int) -> str:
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
            text = prefix + lay(x, at + len(prefix), after, indent)
            out, cur, indent = out + text, _column(at, text), _indent(indent, text)
        if comma:
            out, cur = out + ",", cur + 1
    return out + closing
