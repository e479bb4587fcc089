"""Scanning the raw text of a rule file around a syntax error, where the parser's tokens do
not reach: the brackets and the ``/*`` comment still open at a point, the end of the token
before it, line and column of an offset. Quotes and comments are skipped as the lexer skips
them (``grammar.lark``). Lines and columns are 1-based, offsets 0-based.
"""

from __future__ import annotations

from posplan.dsl.ast import Span


def line_col(text: str, pos: int) -> tuple[int, int]:
    """Line and column of offset ``pos``."""
    line = text.count("\n", 0, pos) + 1
    return line, pos - (text.rfind("\n", 0, pos) + 1) + 1


def open_brackets(text: str, end: int) -> tuple[list[tuple[str, int]], int | None]:
    """The brackets still open at ``end`` (each with its offset), and the offset of a
    ``/*`` comment left open there (None if there is none). Quotes and comments are skipped,
    so a bracket inside ``'...'`` or after ``%`` does not count.
    """
    stack: list[tuple[str, int]] = []
    i = 0
    while i < end:
        ch = text[i]
        if ch in "'\"":
            close = text.find(ch, i + 1)
            while close != -1 and text[close - 1] == "\\":
                close = text.find(ch, close + 1)
            newline = text.find("\n", i)
            if close == -1 or (newline != -1 and newline < close):
                i = newline if newline != -1 else end
                continue
            i = close + 1
            continue
        if ch in "%#":
            newline = text.find("\n", i)
            i = newline if newline != -1 else end
            continue
        if text.startswith("/*", i):
            close = text.find("*/", i + 2)
            if close == -1 or close >= end:
                return stack, i
            i = close + 2
            continue
        if ch in "([":
            stack.append((ch, i))
        elif ch in ")]" and stack:
            stack.pop()
        i += 1
    return stack, None


def previous_token_end(text: str, pos: int) -> tuple[int, int] | None:
    """Line and column just after the last non-blank character before ``pos``, skipping
    comments; None when there is none.
    """
    i = pos - 1
    while i >= 0:
        line_start = text.rfind("\n", 0, i + 1) + 1
        line = text[line_start : i + 1]
        cut = _strip_comment(line)
        stripped = cut.rstrip()
        if stripped:
            line_no = text.count("\n", 0, line_start) + 1
            return line_no, len(stripped) + 1
        i = line_start - 2
    return None


def _strip_comment(line: str) -> str:
    quote = None
    for k, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch in "%#":
            return line[:k]
    return line


def span_at(text: str, pos: int, width: int = 1) -> Span:
    """The span of ``width`` characters from offset ``pos`` (on one line)."""
    line, col = line_col(text, pos)
    return Span(line, col, line, col + width)
