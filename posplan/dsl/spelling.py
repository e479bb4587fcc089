"""How posplan notation spells a name or a text: the lexical rules of ``grammar.lark``'s
``ATOM``, ``QATOM`` and ``STRING`` tokens, read one way and written the other (DESIGN.md §4).

One function decides whether an atom must be quoted (:func:`needs_quotes`), one writes a
quoted text with its escapes (:func:`quoted`), and one reads a quoted token back
(:func:`unquoted`); the three share the one table of escapes, :data:`ESCAPES`. Numbers are
written by :func:`number_text`. The formatter
writes the syntax tree with them, and :mod:`posplan.compiler.writer` writes compiled terms in
posplan notation with them, so a name is spelled the same wherever posplan writes it.
"""

from __future__ import annotations

import re
import sys

#: An atom the lexer reads bare (``ATOM`` in the grammar): words of ASCII letters, digits and
#: underscores, the first lower case, joined by inner hyphens (``within-view-of``).
ATOM_PATTERN = r"[a-z][A-Za-z0-9_]*(?:-[a-z][A-Za-z0-9_]*)*"
#: A quoted atom (``QATOM`` in the grammar): on one line, ``''`` or ``\'`` for a quote.
QUOTED_ATOM_PATTERN = r"'(?:[^'\\\n]|\\.|'')*'"
BARE_ATOM = re.compile(ATOM_PATTERN + r"\Z")

#: Words the lexer reads as keywords where an atom could also stand (``?not G``, ``X is Y``,
#: ``A mod B``): written alone they are quoted, so that they read back as atoms.
KEYWORDS = frozenset({"not", "is", "mod", "rem"})

#: The escapes of quoted atoms and strings: the letter after the backslash and the character
#: it stands for. Any other escape is an error, as in SWI-Prolog.
ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "0": "\0", "\\": "\\", "'": "'", '"': '"'}

# Written escapes: every character of the table but the quotes, which are escaped only
# inside their own kind of quotes. \r and \0 are among them: a raw carriage return would not
# survive reading a file, and a raw NUL is easily lost.
_WRITTEN = {c: "\\" + letter for letter, c in ESCAPES.items() if c not in "'\""}
_READ = re.compile(r"\\(.)|''")
_READ_ESCAPE_ONLY = re.compile(r"\\(.)")


class UnknownEscape(ValueError):
    """A backslash followed by a letter that is not one of :data:`ESCAPES`."""

    def __init__(self, char: str) -> None:
        super().__init__(f"unknown escape `\\{char}`")
        self.char = char


def needs_quotes(name: str, functor: bool = False) -> bool:
    """Whether the atom ``name`` must be quoted to read back as itself: as an argument (or
    anywhere a term stands), or with ``functor`` as the name of a compound term, which
    touches its bracket, so that keywords need no quotes there, but ``[]`` does.
    """
    if name == "[]":
        return functor
    return BARE_ATOM.match(name) is None or (not functor and name in KEYWORDS)


def quoted(text: str, mark: str) -> str:
    """``text`` between ``mark`` quotes (``'`` for an atom, ``"`` for a string), escaped."""
    escaped = "".join(_WRITTEN.get(c, "\\" + c if c == mark else c) for c in text)
    return mark + escaped + mark


def atom_text(name: str, functor: bool = False) -> str:
    """The atom ``name`` as posplan notation writes it: bare if it may be, else quoted."""
    return quoted(name, "'") if needs_quotes(name, functor) else name


def unquoted(token: str) -> str:
    """The text of a quoted token (``'it''s'``, ``"a\\nb"``): in a quoted atom a doubled
    ``''`` stands for one quote; in both atoms and strings the escapes of :data:`ESCAPES`
    apply. Raises :class:`UnknownEscape` for any other escape, rather than change the text.
    """
    body = token[1:-1]
    if "\\" not in body and "''" not in body:
        return body

    def replace(m: re.Match[str]) -> str:
        if m.group(0) == "''":
            return "'"
        char = m.group(1)
        if char not in ESCAPES:
            raise UnknownEscape(char)
        return ESCAPES[char]

    return (_READ if token[0] == "'" else _READ_ESCAPE_ONLY).sub(replace, body)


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


def number_text(value: int | float) -> str:
    """A number as posplan notation writes it: ``3``, ``-2``, ``0.5``, ``1e+16``: for a float
    Python's shortest text that reads back as the same float, in one of the grammar's forms
    (``FLOAT``, after a ``-`` for a negative one). Infinities and NaN have no literal.
    """
    return repr(value) if isinstance(value, float) else int_text(value)
