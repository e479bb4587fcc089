"""A source text with its name, and the making of diagnostics that point into it."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from posplan.dsl.ast import Span
from posplan.errors import Diagnostic


@dataclass(slots=True)
class Source:
    """The text of one ``.rules`` file (or of a goal typed on the command line)."""

    path: str
    text: str
    _lines: list[str] | None = field(default=None, repr=False)

    def line(self, number: int) -> str:
        """Line ``number`` (1-based) without its newline, or "" past the end.

        Lines end at ``\\n`` only (a ``\\r`` before it is dropped), as the parser counts
        them: ``str.splitlines`` would also break at a form feed, ``\\x1c`` or ``\\u2028``
        and show the wrong line under a caret.
        """
        if self._lines is None:
            self._lines = [line.removesuffix("\r") for line in self.text.split("\n")]
        if 1 <= number <= len(self._lines):
            return self._lines[number - 1]
        return ""

    def diagnostic(
        self,
        severity: str,
        code: str,
        message: str,
        span: Span,
        hint: str | None = None,
        notes: Iterable[str] = (),
    ) -> Diagnostic:
        line = max(span.line, 1)
        column = max(span.column, 1)
        if span.end_line == span.line and span.end_column > span.column:
            width = span.end_column - span.column
        else:
            width = 1
        return Diagnostic(
            severity=severity,
            code=code,
            message=message,
            path=self.path,
            line=line,
            column=column,
            width=width,
            source_line=self.line(line),
            hint=hint,
            notes=tuple(notes),
        )
