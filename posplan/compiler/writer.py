"""The one writer of compiled terms as text, in the two notations posplan reads and writes
(paper §2.3: rules are Horn clauses "as in Prolog"; DESIGN.md §3: the compiler owns terms).

- **Prolog notation** (:func:`term_text`): as SWI-Prolog's ``writeq`` writes a term with
  operators ignored (``write_term(T, [quoted(true), ignore_ops(true)])``), so that an answer
  reads back in any Prolog and compares equal, byte for byte, with SWI-Prolog's own. Atoms
  are quoted by :func:`prolog_needs_quotes`, quoted text escaped by :func:`prolog_quoted`.
  The Prolog export (:mod:`posplan.compiler.prolog`) writes clauses with it, quoting every
  atom that is not a plain ASCII word (``portable``) and naming variables as the source did.
- **posplan notation** (:func:`rules_text`, :func:`pretty`): as a ``.rules`` file writes a
  term, atoms spelled by :mod:`posplan.dsl.spelling` (hyphenated atoms bare), operators
  infix, part paths dotted (``ag.right_hand``). :func:`rules_text` is exact: it reads back
  through posplan's parser as the same term. :func:`pretty` is for a person: floats rounded
  to the thousandth, the planner's time points written ``t3``.

Unbound variables are written ``_A``, ``_B``, ... by slot; a query's answers number them in
order of first appearance (:func:`posplan.engine.runtime.resolve`), so that variables shared
between the values of several goal variables keep one name. Writing is iterative, so a
deeply nested term or a long list is written too.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from posplan.compiler.terms import CONS, NIL, PART, Str, Struct, Term, Var, list_items
from posplan.dsl.spelling import atom_text, int_text, needs_quotes, number_text, quoted

#: Characters that make up a symbol atom (``+``, ``=..``, ``\==``), written bare by writeq.
SYMBOL_CHARS = frozenset("#$&*+-./:<=>?@^~\\")
#: Atoms writeq writes bare although they are neither words nor symbol atoms.
SOLO_ATOMS = frozenset({"[]", "!", ";", "{}"})
#: The binary operators posplan notation writes infix (the grammar's comparisons and
#: arithmetic); any other compound term is written in functional notation.
INFIX = frozenset(
    {"<", "=<", ">", ">=", "=", "=:=", "=\\=", "==", "\\==", "\\=", "is"}
    | {"+", "-", "*", "/", "//", "mod", "rem", "^", "**"}
)
#: The planner's time points (:mod:`posplan.planner.timing`), ``'$t'(3)``.
TIME_POINT = "$t"

#: The control characters SWI-Prolog writes as a letter escape (the others as ``\u0001``).
_CONTROL = {c: "\\" + letter for c, letter in zip("\n\t\r\a\b\f\v", "ntrabfv", strict=True)}


def _plain_word(name: str) -> bool:
    """A lower-case ASCII letter, then ASCII letters, digits and underscores."""
    return bool(name) and "a" <= name[0] <= "z" and name.isascii() and _word_tail(name)


def _word_tail(name: str) -> bool:
    # Letters, decimal digits and underscores continue a word in SWI-Prolog; other numeric
    # characters (``½``, ``²``) end it, so an atom holding one is quoted.
    return all(c.isalpha() or c.isdecimal() or c == "_" for c in name)


def prolog_needs_quotes(name: str, portable: bool = False) -> bool:
    """Whether ``writeq`` quotes the atom ``name``: not when it reads back bare as the same
    atom (a word that starts with a lower-case letter, a symbol atom, a solo atom). With
    ``portable``, every atom but ``[]`` and the plain ASCII words is quoted, so that the text
    reads the same in any Prolog, whatever its character tables.
    """
    if name == NIL or _plain_word(name):
        return False
    if portable or not name:
        return True
    if name in SOLO_ATOMS:
        return False
    if name[0].isalpha() and name[0].islower() and _word_tail(name):
        return False
    # `/*` would open a comment; elsewhere in a symbol atom it is read as part of it.
    symbols = name != "." and not name.startswith("/*") and all(c in SYMBOL_CHARS for c in name)
    return not symbols


def prolog_quoted(text: str, mark: str) -> str:
    """``text`` between ``mark`` quotes, escaped as SWI-Prolog writes quoted text: ``\\n``,
    ``\\r``... and other control characters as ``\\u0001``.
    """
    out = [mark]
    for c in text:
        if c == "\\":
            out.append("\\\\")
        elif c == mark:
            out.append("\\" + mark)
        elif c in _CONTROL:
            out.append(_CONTROL[c])
        elif c < " " or c == "\x7f":
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    out.append(mark)
    return "".join(out)


def prolog_atom(name: str, portable: bool = False) -> str:
    """The atom ``name`` in Prolog notation (see :func:`prolog_needs_quotes`)."""
    return prolog_quoted(name, "'") if prolog_needs_quotes(name, portable) else name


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
    """The name of variable slot ``n``: ``_A`` ... ``_Z``, then ``_A1`` ..."""
    letter = chr(ord("A") + n % 26)
    return f"_{letter}" if n < 26 else f"_{letter}{n // 26}"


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


@dataclass(frozen=True)
class _Notation:
    """How one notation writes each kind of term."""

    atom: Callable[[str], str]
    functor: Callable[[str], str]
    float: Callable[[float], str]
    var: Callable[[int], str]
    string: Callable[[str], str]
    comma: str
    bar: str
    infix: bool  # posplan notation: operators infix, part paths dotted
    report: bool  # for a person: time points as ``t3``, every part path dotted


def _prolog(portable: bool = False, var: Callable[[int], str] = var_name) -> _Notation:
    def atom(name: str) -> str:
        return prolog_atom(name, portable)

    return _Notation(
        atom=atom,
        functor=atom,
        float=float_text,
        var=var,
        string=_prolog_string,
        comma=",",
        bar="|",
        infix=False,
        report=False,
    )


def _prolog_string(text: str) -> str:
    return prolog_quoted(text, '"')


def _functor_text(name: str) -> str:
    return atom_text(name, functor=True)


def _string_text(text: str) -> str:
    return quoted(text, '"')


_PROLOG = _prolog()
_RULES = _Notation(
    atom=atom_text,
    functor=_functor_text,
    float=number_text,
    var=var_name,
    string=_string_text,
    comma=", ",
    bar=" | ",
    infix=True,
    report=False,
)
_PRETTY = replace(_RULES, float=_pretty_float, report=True)


def _cut(text: str, max_chars: int | None) -> str:
    if max_chars is not None and len(text) > max_chars:
        return text[: max_chars - 3] + "..."
    return text


def term_text(
    t: Term,
    max_chars: int | None = None,
    names: Sequence[str] | None = None,
    portable: bool = False,
) -> str:
    """``t`` in Prolog notation, as ``writeq`` writes it with operators ignored; cut to
    ``max_chars`` (ending ``...``) if given. ``names`` names the variables by slot (as a
    clause's source did; ``_V7`` past their end) and ``portable`` quotes every atom but the
    plain words, as the Prolog export writes a clause.
    """
    notation = _PROLOG
    if names is not None or portable:
        notation = _prolog(portable, var_name if names is None else _source_names(names))
    out: list[str] = []
    _write(t, out, notation)
    return _cut("".join(out), max_chars)


def _source_names(names: Sequence[str]) -> Callable[[int], str]:
    def name(slot: int) -> str:
        return names[slot] if slot < len(names) else f"_V{slot}"

    return name


def rules_text(t: Term) -> str:
    """``t`` in posplan notation, exactly: the text reads back through posplan's parser as
    the same term (up to the names of variables). Infinities and NaN have no posplan
    literal; they are written as Python writes them.
    """
    out: list[str] = []
    _write(t, out, _RULES)
    return "".join(out)


def pretty(t: Term, max_chars: int | None = None) -> str:
    """``t`` as posplan's own notation writes it, for reports: operators infix, part
    paths dotted (``ag.right_hand``), time points ``t3``, hyphenated atoms bare, floats
    rounded to the thousandth (:func:`_pretty_float`). Exact answers (``posplan query``)
    are written by :func:`term_text` instead.
    """
    out: list[str] = []
    _write(t, out, _PRETTY)
    return _cut("".join(out), max_chars)


class _Text:
    """Literal text among the terms of :func:`_write`'s work stack."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text


def _write(t: Term, out: list[str], notation: _Notation) -> None:
    """Append the text of ``t`` in ``notation``. Iterative: a work stack of literal text
    and ``(term, top)`` pairs (an operand of an infix operator is not at the top).
    """
    work: list[object] = [(t, True)]
    while work:
        item = work.pop()
        if type(item) is _Text:
            out.append(item.text)
            continue
        x, top = item  # type: ignore[misc]
        if isinstance(x, Var):
            out.append(notation.var(x.slot))
        elif isinstance(x, str):
            out.append(notation.atom(x))
        elif isinstance(x, Str):
            out.append(notation.string(x.value))
        elif isinstance(x, Struct):
            work.extend(reversed(_parts(x, top, notation)))
        elif isinstance(x, float):
            out.append(notation.float(x))
        else:
            out.append(int_text(x))  # type: ignore[arg-type]


def _parts(t: Struct, top: bool, notation: _Notation) -> list[object]:
    """The pieces of a compound term, in order: text, and ``(subterm, top)`` pairs (an
    operand of an infix operator is bracketed if it is infix itself).
    """
    comma = _Text(notation.comma)
    if t.name == CONS and len(t.args) == 2:
        items, tail = list_items(t)
        parts: list[object] = [_Text("[")]
        for i, item in enumerate(items):
            if i:
                parts.append(comma)
            parts.append((item, True))
        if tail != NIL:
            parts.extend([_Text(notation.bar), (tail, True)])
        parts.append(_Text("]"))
        return parts
    if notation.report and t.name == TIME_POINT and len(t.args) == 1:
        return [_Text(f"t{t.args[0]}")]
    if notation.infix and t.name == PART and len(t.args) == 2 and _path_ends(t, notation):
        return [(t.args[0], False), _Text("."), (t.args[1], False)]
    if notation.infix and t.name in INFIX and len(t.args) == 2:
        infix = [(t.args[0], False), _Text(f" {t.name} "), (t.args[1], False)]
        return infix if top else [_Text("("), *infix, _Text(")")]
    parts = [_Text(notation.functor(t.name) + "(")]
    for i, arg in enumerate(t.args):
        if i:
            parts.append(comma)
        parts.append((arg, True))
    parts.append(_Text(")"))
    return parts


def _path_ends(t: Struct, notation: _Notation) -> bool:
    """Whether a part path can be written dotted: its owner and part are variables or bare
    atoms (the grammar takes nothing else there); a report dots every path.
    """
    if notation.report:
        return True
    return all(
        isinstance(a, Var) or (isinstance(a, str) and a != NIL and not needs_quotes(a))
        for a in t.args
    )
