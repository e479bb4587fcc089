"""A fast path of the parser for lines that are plain facts (paper §2.3: Prolog facts are
rules without a body), such as the 200,000 lines of a table of parts.

The LALR driver (:mod:`posplan.dsl.lalr_driver`) spends about 5 µs a token; a file of facts
needs none of its generality. :func:`parse_items` takes each line that holds one fact and
nothing else — ``name(arg, ...).``, its arguments variables, atoms, numbers (a minus sign
touching the digits makes a negative number), strings, lists and compound terms of the same,
then optionally a ``%`` or ``#`` comment — and builds its AST nodes here, with the grammar's
own token patterns and the transformer's own constructors and unquoting. Every other line is
left to the full parser, which parses the text with the fast lines emptied (line numbers and
columns stay those of the original), and the two lists of items are merged by position.

A line is taken only at a clause boundary (what came before it ends with a full stop), and
not at all in a text with a block comment (``/*`` could hide it). Anything the fast path is
not sure of (an escape in a quoted atom, a 4,000-digit integer, an infinite float) goes to the
full parser; and if that parser fails anywhere, the caller parses the original text with it
alone, so diagnostics are the full grammar's, at the same places.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from posplan.dsl import ast
from posplan.dsl.spelling import ATOM_PATTERN, QUOTED_ATOM_PATTERN
from posplan.dsl.transform import (
    _MAX_DIGITS,
    ShapeError,
    _Atom,
    _Clause,
    _Compound,
    _ListTerm,
    _Number,
    _Span,
    _String,
    _unquote,
    _Var,
)

_ATOM = ATOM_PATTERN
_QATOM = QUOTED_ATOM_PATTERN
#: One token of a fact line; the group number says which (see the ``_T...`` names).
_TOKEN = re.compile(
    rf"""[ \t\f\r]*(?:
    ((?:{_ATOM}|{_QATOM})\()                        # 1 functor and its parenthesis
    |(-?\d+\.\d+(?:[eE][+-]?\d+)?|-?\d+[eE][+-]?\d+) # 2 float
    |(-?\d+)                                         # 3 integer
    |({_ATOM})                                       # 4 atom
    |({_QATOM})                                      # 5 quoted atom
    |([A-Z_][A-Za-z0-9_]*)                           # 6 variable
    |("(?:[^"\\\n]|\\.)*")                           # 7 string
    |([,)\[\]|])                                     # 8 punctuation
    )""",
    re.VERBOSE,
)
_T_FUNCTOR, _T_FLOAT, _T_INT, _T_ATOM, _T_QATOM, _T_VAR, _T_STRING, _T_PUNCT = range(1, 9)
#: What may follow a fact's closing parenthesis on its line: its full stop, then layout or
#: a comment.
_END = re.compile(r"[ \t\f\r]*\.(?:[ \t\f\r]*(?:[%#].*)?)?\Z")
#: A line's code before any comment: quoted text may hold `%`, `#` and `.`.
_CODE = re.compile(r"""(?:[^'"%#\n]|'(?:[^'\\\n]|\\.|'')*'|"(?:[^"\\\n]|\\.)*")*""")
_BLANK = re.compile(r"[ \t\f\r]*(?:[%#].*)?\Z")


class _NotFast(Exception):
    """This line is not for the fast path."""


def parse_items(text: str, full: Callable[[str], tuple[ast.Item, ...]]) -> tuple[ast.Item, ...]:
    """The items of ``text``: fact lines parsed here, the rest by ``full`` (which raises on
    a syntax error, as the whole text's parse would at the same place).
    """
    if "/*" in text:
        return full(text)
    lines = text.split("\n")
    fast: list[ast.Item] = []
    boundary = True
    for number, line in enumerate(lines, 1):
        if boundary and line and line[0] not in "%#":
            try:
                fast.append(_fact(line, number))
            except _NotFast:
                pass
            else:
                lines[number - 1] = ""
                continue
        if _BLANK.match(line):
            continue
        stop = _CODE.match(line).end()  # type: ignore[union-attr]
        if stop < len(line) and line[stop] not in "%#":
            boundary = False  # a quote left open: a syntax error, for the full parser
        else:
            boundary = line[:stop].rstrip().endswith(".")
    if not fast:
        return full(text)
    rest = "\n".join(lines)
    if not rest.strip():
        return tuple(fast)
    try:
        slow = full(rest)
    except Exception:  # noqa: BLE001 - the whole text's own error, from the whole text
        return full(text)
    return _merge(fast, slow)


def _merge(a: list[ast.Item], b: tuple[ast.Item, ...]) -> tuple[ast.Item, ...]:
    """Two lists of items, each in text order, as one."""
    if not b:
        return tuple(a)
    out: list[ast.Item] = []
    i = j = 0
    while i < len(a) and j < len(b):
        sa, sb = a[i].span, b[j].span
        if (sa.line, sa.column) < (sb.line, sb.column):
            out.append(a[i])
            i += 1
        else:
            out.append(b[j])
            j += 1
    out.extend(a[i:])
    out.extend(b[j:])
    return tuple(out)


def _fact(line: str, number: int) -> ast.Clause:
    """The fact on ``line`` (line ``number`` of the text), or :class:`_NotFast`."""
    m = _TOKEN.match(line)
    if m is None or m.lastindex != _T_FUNCTOR:
        raise _NotFast
    head, pos = _compound(line, number, m)
    end = _END.match(line, pos)
    if end is None:
        raise _NotFast
    stop = line.index(".", pos)
    span = _Span(number, head.span.column, number, stop + 2)
    return _Clause(head, (), "fact", None, (), "=>", span)


#: Deeper terms go to the full parser, which reports a term nested too deeply for Python.
_DEEPEST = 64


def _compound(line: str, number: int, m: re.Match[str], depth: int = 0) -> tuple[ast.Compound, int]:
    """The compound term whose functor token is ``m``, and where it ends."""
    if depth > _DEEPEST:
        raise _NotFast
    functor_text = m.group(_T_FUNCTOR)[:-1]
    start = m.start(_T_FUNCTOR)
    functor = _text(functor_text, number, start) if functor_text[0] == "'" else functor_text
    args: list[ast.Term] = []
    pos = m.end()
    while True:
        arg, pos = _term(line, number, pos, depth + 1)
        args.append(arg)
        sep = _TOKEN.match(line, pos)
        if sep is None or sep.lastindex != _T_PUNCT:
            raise _NotFast
        pos = sep.end()
        if sep.group(_T_PUNCT) == ")":
            return _Compound(functor, tuple(args), _Span(number, start + 1, number, pos + 1)), pos
        if sep.group(_T_PUNCT) != ",":
            raise _NotFast


def _term(line: str, number: int, pos: int, depth: int) -> tuple[ast.Term, int]:
    """The argument starting at ``pos`` (after layout), and where it ends."""
    m = _TOKEN.match(line, pos)
    if m is None:
        raise _NotFast
    kind = m.lastindex
    start, end = m.start(kind), m.end(kind)  # type: ignore[arg-type]
    text = m.group(kind)  # type: ignore[arg-type]
    if kind == _T_FUNCTOR:
        return _compound(line, number, m, depth)
    span = _Span(number, start + 1, number, end + 1)
    if kind == _T_ATOM:
        return _Atom(text, span), end
    if kind == _T_VAR:
        return _Var(text, span), end
    if kind == _T_INT:
        if len(text) > _MAX_DIGITS:
            raise _NotFast
        return _Number(int(text), span), end
    if kind == _T_FLOAT:
        value = float(text)
        if value in (float("inf"), float("-inf")):
            raise _NotFast
        return _Number(value, span), end
    if kind == _T_QATOM:
        return _Atom(_text(text, number, start), span), end
    if kind == _T_STRING:
        return _String(_text(text, number, start), span), end
    if text == "[":
        return _list(line, number, start, end, depth)
    raise _NotFast


def _list(line: str, number: int, start: int, pos: int, depth: int) -> tuple[ast.Term, int]:
    """The list whose ``[`` is at ``start``; ``pos`` is just after it."""
    if depth > _DEEPEST:
        raise _NotFast
    m = _TOKEN.match(line, pos)
    if m is not None and m.lastindex == _T_PUNCT and m.group(_T_PUNCT) == "]":
        return _Atom("[]", _Span(number, start + 1, number, m.end() + 1)), m.end()
    items: list[ast.Term] = []
    tail = None
    while True:
        item, pos = _term(line, number, pos, depth + 1)
        items.append(item)
        sep = _TOKEN.match(line, pos)
        if sep is None or sep.lastindex != _T_PUNCT:
            raise _NotFast
        pos = sep.end()
        mark = sep.group(_T_PUNCT)
        if mark == "|":
            tail, pos = _term(line, number, pos, depth + 1)
            close = _TOKEN.match(line, pos)
            if close is None or close.lastindex != _T_PUNCT or close.group(_T_PUNCT) != "]":
                raise _NotFast
            pos = close.end()
            mark = "]"
        if mark == "]":
            return _ListTerm(tuple(items), tail, _Span(number, start + 1, number, pos + 1)), pos
        if mark != ",":
            raise _NotFast


def _text(quoted: str, number: int, start: int) -> str:
    """The text of a quoted atom or string; an escape the transformer would refuse (or
    any escape at all, which is rare in a table) leaves the line to the full parser.
    """
    if "\\" in quoted:
        raise _NotFast
    try:
        return _unquote(quoted)
    except ShapeError:  # pragma: no cover - without a backslash nothing can be refused
        raise _NotFast from None
