"""posplan's one error root and the diagnostics it carries.

Every problem a user can cause surfaces as a :class:`PosplanError`; the command line prints it
and exits with its ``exit_code`` (2 for bad input or usage, DESIGN.md §10), never with a
traceback. Errors in source text carry :class:`Diagnostic` objects that print as
``file:line:col: error: message`` followed by the line and a caret (STYLE.md habit 5).

Whatever a user's file holds reaches the terminal only through :func:`escape_controls`: an
ESC sequence in a rule file (``ESC[2J`` clears the screen), a NUL, a carriage return or a
bidirectional override (which reorders what the reader sees, DESIGN.md §11) is shown as its
escape (``\\x1b``, ``\\u202e``), and the caret under a source line counts the escapes.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from dataclasses import dataclass, field

#: What a terminal would act on rather than show: the C0 controls but the newline (which
#: only posplan's own messages hold: source lines never do), DEL, the C1 controls, the
#: bidirectional marks, embeddings, overrides and isolates, and the line and paragraph
#: separators.
_CONTROLS = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u2028-\u202e\u2066-\u2069]")


def _escape_one(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def escape_controls(text: str) -> str:
    """``text`` with every character a terminal would act on shown as its escape
    (``\\x1b``, ``\\x00``, ``\\u202e``); newlines are kept.
    """
    return _CONTROLS.sub(_escape_one, text)


#: The most characters of a source line a diagnostic shows [characters]: a longer line is
#: cut to a window round the column, marked with "...", so one line cannot flood a terminal.
SHOWN_LINE = 120


def _window(text: str, start: int) -> tuple[str, int]:
    """``text`` cut to at most about :data:`SHOWN_LINE` characters round ``start``, and
    where ``start`` falls in the cut text.
    """
    if len(text) <= SHOWN_LINE:
        return text, start
    first = max(0, min(start - SHOWN_LINE // 3, len(text) - SHOWN_LINE))
    cut = text[first : first + SHOWN_LINE]
    head = "..." if first > 0 else ""
    tail = "..." if first + SHOWN_LINE < len(text) else ""
    return head + cut + tail, start - first + len(head)


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One message about a place in a source file.

    ``line`` and ``column`` are 1-based; ``width`` is how many characters the caret marks.
    ``code`` names the kind of problem (``unknown-predicate``, ``singleton``...) for tools and
    tests; ``hint`` is a likely fix ("did you mean `within-view-of`?").
    """

    severity: str
    code: str
    message: str
    path: str
    line: int
    column: int
    width: int = 1
    source_line: str = ""
    hint: str | None = None
    notes: tuple[str, ...] = field(default=())

    @property
    def location(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"

    def render(self) -> str:
        """The diagnostic as text: header, source line, caret, then hint and notes."""
        out = [escape_controls(f"{self.location}: {self.severity}: {self.message}")]
        if self.source_line:
            text = self.source_line.expandtabs(1)
            start = max(self.column - 1, 0)
            text, start = _window(text, start)
            gutter = f"{self.line:>5} | "
            out.append(gutter + escape_controls(text))
            pad = " " * (len(gutter) - 2) + "| "
            width = max(1, min(self.width, max(len(text) - start, 1)))
            # The caret sits under the escaped text: each escape is several characters wide.
            shift = len(escape_controls(text[:start]))
            marked = max(1, len(escape_controls(text[start : start + width])))
            out.append(pad + " " * shift + "^" + "~" * (marked - 1))
        for note in self.notes:
            out.append(escape_controls(f"      = note: {note}"))
        if self.hint:
            out.append(escape_controls(f"      = help: {self.hint}"))
        return "\n".join(out)

    def to_json(self) -> dict[str, object]:
        return {
            "severity": self.severity,
            "code": self.code,
            "message": self.message,
            "path": self.path,
            "line": self.line,
            "column": self.column,
            "hint": self.hint,
            "notes": list(self.notes),
        }


class PosplanError(Exception):
    """The root of every error that posplan reports to its user.

    ``exit_code`` is what the command line exits with: 2 for bad input or usage.
    """

    exit_code = 2

    def render(self) -> str:
        return escape_controls(f"error: {self}")


class UsageError(PosplanError):
    """A command was called wrongly, or a file it names cannot be read."""


class SourceError(PosplanError):
    """Errors in ``.rules`` text, each a :class:`Diagnostic`; warnings found on the way ride
    along so that a caller can still show them.
    """

    def __init__(self, diagnostics: list[Diagnostic] | tuple[Diagnostic, ...]) -> None:
        self.diagnostics = tuple(diagnostics)
        errors = [d for d in self.diagnostics if d.severity == "error"]
        first = errors[0] if errors else self.diagnostics[0]
        super().__init__(f"{first.location}: {first.message}")

    @property
    def errors(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == "error")

    def render(self) -> str:
        return render_all(self.diagnostics)


def render_all(diagnostics: tuple[Diagnostic, ...] | list[Diagnostic]) -> str:
    """Diagnostics as text, errors first, each in file order."""
    ordered = sorted(diagnostics, key=lambda d: d.severity != "error")
    return "\n".join(d.render() for d in ordered)


#: How alike a name and a candidate must be to suggest it: difflib's ratio, from 0 to 1.
CLOSE_ENOUGH = 0.6


def close_names(name: str, candidates: Iterable[str], n: int = 1) -> list[str]:
    """The at most ``n`` candidates closest to ``name``, closest first, each with difflib's
    ratio at least :data:`CLOSE_ENOUGH`; empty when nothing is close. For a caller that
    words its own suggestion; :func:`did_you_mean` words the usual one.
    """
    return difflib.get_close_matches(name, list(candidates), n=n, cutoff=CLOSE_ENOUGH)


def did_you_mean(
    name: str, candidates: Iterable[str], *, quote: str = "`", prefix: str = ""
) -> str | None:
    """A "did you mean `x`?" for the candidate closest to ``name`` (see :func:`close_names`),
    or None when nothing is close. ``prefix`` is written before the candidate (a task file's
    table name, for instance); ``quote`` is the quote a message's names use.
    """
    close = close_names(name, candidates)
    return f"did you mean {quote}{prefix}{close[0]}{quote}?" if close else None
