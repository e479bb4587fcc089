"""Writing answers as Prolog terms, the way SWI-Prolog's ``writeq`` writes them with
operators ignored (``write_term(T, [quoted(true), ignore_ops(true)])``), so that an answer
can be read back by any Prolog and compared with SWI-Prolog's own (paper §2.3: rules are
Horn clauses "as in Prolog").

Unbound variables are written ``_A``, ``_B``, ... in order of first appearance in an answer,
so that variables shared between the values of several goal variables keep one name.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from posplan.compiler.terms import CONS, NIL, Str, Struct, Term, Var, list_items

SYMBOL_CHARS = frozenset("#$&*+-./:<=>?@^~\\")
SOLO_ATOMS = frozenset({"[]", "!", ";", "{}"})


def quote_atom(name: str) -> str:
    """``name`` as ``writeq`` writes an atom: bare when it reads back as the same atom."""
    if name in SOLO_ATOMS:
        return name
    if (
        name
        and name[0].isalpha()
        and name[0].islower()
        and all(c.isalnum() or c == "_" for c in name)
    ):
        return name
    if name and name != "." and all(c in SYMBOL_CHARS for c in name):
        return name
    return "'" + _escape(name, "'") + "'"


_CONTROL = {"\n": "\\n", "\t": "\\t", "\r": "\\r", "\a": "\\a", "\b": "\\b",
            "\f": "\\f", "\v": "\\v"}  # fmt: skip


def _escape(text: str, quote: str) -> str:
    """Quoted-text escapes as SWI-Prolog writes them: ``\\n``, ``\\r``... and other
    control characters as ``\\u0001``.
    """
    out = []
    for c in text:
        if c == "\\":
            out.append("\\\\")
        elif c == quote:
            out.append("\\" + quote)
        elif c in _CONTROL:
            out.append(_CONTROL[c])
        elif c < " " or c == "\x7f":
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return "".join(out)


def float_text(x: float) -> str:
    """A float as SWI-Prolog writes it: the first of ``%.15g``, ``%.16g``, ``%.17g`` that
    reads back as the same float, with ``.0`` added where C leaves no dot, and the exponent
    without leading zeros (``5.0e-7``, ``1.0e+15``, ``1000000000000000.5``).
    """
    if x != x:
        return "1.5NaN"
    if x in (float("inf"), float("-inf")):
        return "1.0Inf" if x > 0 else "-1.0Inf"
    for precision in (15, 16, 17):
        text = f"{x:.{precision}g}"
        if float(text) == x:
            break
    mantissa, e, exponent = text.partition("e")
    if "." not in mantissa and mantissa.lstrip("-").isdigit():
        mantissa += ".0"
    if not e:
        return mantissa
    sign = exponent[0] if exponent[0] in "+-" else ""
    return f"{mantissa}e{sign}{exponent.lstrip('+-').lstrip('0') or '0'}"


def var_name(n: int) -> str:
    letter = chr(ord("A") + n % 26)
    return f"_{letter}" if n < 26 else f"_{letter}{n // 26}"


def term_text(t: Term, max_chars: int | None = None) -> str:
    """Compiled term ``t`` in canonical Prolog syntax (iterative over list tails)."""
    out: list[str] = []
    _write(t, out)
    text = "".join(out)
    if max_chars is not None and len(text) > max_chars:
        return text[: max_chars - 3] + "..."
    return text


def _write(t: Term, out: list[str], pretty: bool = False) -> None:
    """Append the text of ``t``: canonical Prolog, or with ``pretty`` posplan's notation
    (see :func:`pretty`). Iterative (a work stack of literal text and ``(term, top)``
    pairs), so deeply nested terms are written too.
    """
    work: list[object] = [(t, True)]
    while work:
        item = work.pop()
        if type(item) is _Text:
            out.append(item.text)
            continue
        x, top = item  # type: ignore[misc]
        if isinstance(x, Var):
            out.append(var_name(x.slot))
        elif isinstance(x, str):
            out.append(_rules_atom(x) if pretty else quote_atom(x))
        elif isinstance(x, Str):
            out.append('"' + _escape(x.value, '"') + '"')
        elif isinstance(x, Struct):
            work.extend(reversed(_parts(x, top, pretty)))
        elif isinstance(x, float):
            out.append(_pretty_float(x) if pretty else float_text(x))
        else:
            out.append(int_text(x))  # type: ignore[arg-type]


class _Text:
    """Literal text among the terms of :func:`_write`'s work stack."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text


def _parts(t: Struct, top: bool, pretty: bool) -> list[object]:
    """The pieces of a compound term, in order: text, and ``(subterm, top)`` pairs (an
    operand of an infix operator is not at the top, so it is bracketed if infix itself).
    """
    comma = _Text(", " if pretty else ",")
    if t.name == CONS and len(t.args) == 2:
        items, tail = list_items(t)
        parts: list[object] = [_Text("[")]
        for i, item in enumerate(items):
            if i:
                parts.append(comma)
            parts.append((item, True))
        if tail != NIL:
            parts.extend([_Text(" | " if pretty else "|"), (tail, True)])
        parts.append(_Text("]"))
        return parts
    if t.name == "$t" and len(t.args) == 1:  # a time point of the planner
        return [_Text(f"t{t.args[0]}")]
    if pretty and t.name == "$part" and len(t.args) == 2:
        return [(t.args[0], False), _Text("."), (t.args[1], False)]
    if pretty and t.name in INFIX and len(t.args) == 2:
        infix = [(t.args[0], False), _Text(f" {t.name} "), (t.args[1], False)]
        return infix if top else [_Text("("), *infix, _Text(")")]
    name = _rules_atom(t.name) if pretty else quote_atom(t.name)
    parts = [_Text(name + "(")]
    for i, arg in enumerate(t.args):
        if i:
            parts.append(comma)
        parts.append((arg, True))
    parts.append(_Text(")"))
    return parts


def _pretty_float(x: float) -> str:
    """A float for a person to read: rounded to the thousandth (a millimetre of a length in
    metres, a milliradian of an angle, finer than the tenth of a degree), trailing zeros
    dropped (``2``, ``0.702``, ``-0.05``), never ``-0``. Float noise (below 1e-6) is 0; a
    smaller constant that rounds to 0 keeps two significant digits (``0.0002``) so a
    tolerance stays visible; beyond a million, six significant digits.
    """
    if x - x != 0:  # inf or NaN: as Prolog writes them
        return float_text(x)
    if abs(x) >= 1e6:
        return f"{x:.6g}"
    rounded = round(x, 3)
    if rounded == 0:
        return "0" if abs(x) < 1e-6 else f"{x:.2g}"
    return f"{rounded:.3f}".rstrip("0").rstrip(".")


def length_text(x: float) -> str:
    """A length [m] for a person to read: to the millimetre, three decimals, never ``-0``."""
    return f"{round(float(x), 3) + 0.0:.3f}"


def point_text(p: Sequence[float]) -> str:
    """A point or vector [m] for a person to read: ``(1.000, -0.550, 0.075)``."""
    return "(" + ", ".join(length_text(v) for v in p) + ")"


def int_text(n: int) -> str:
    """An integer in decimal, however long (Python refuses more than 4300 digits unless
    asked; Prolog's integers are unbounded).
    """
    try:
        return str(n)
    except ValueError:
        old = sys.get_int_max_str_digits()
        sys.set_int_max_str_digits(0)
        try:
            return str(n)
        finally:
            sys.set_int_max_str_digits(old)


INFIX = frozenset({"<", "=<", ">", ">=", "=", "=:=", "=\\=", "==", "\\==", "\\=", "is",
                   "+", "-", "*", "/", "//", "mod", "rem", "^", "**"})  # fmt: skip


def _rules_atom(name: str) -> str:
    """An atom as a ``.rules`` file writes it: hyphenated names (``within-view-of``) bare."""
    parts = name.split("-")
    if (
        name
        and name[0].islower()
        and all(p and all(c.isalnum() or c == "_" for c in p) for p in parts)
    ):
        return name
    return quote_atom(name)


def pretty(t: Term, max_chars: int | None = None) -> str:
    """``t`` as posplan's own notation writes it, for reports: operators infix, part
    paths dotted (``ag.right_hand``), time points ``t3``, hyphenated atoms bare, floats
    rounded to the thousandth (:func:`_pretty_float`). Exact answers (``posplan query``)
    are written by :func:`term_text` instead.
    """
    out: list[str] = []
    _write(t, out, pretty=True)
    text = "".join(out)
    if max_chars is not None and len(text) > max_chars:
        return text[: max_chars - 3] + "..."
    return text
