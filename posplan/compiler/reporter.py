"""Collecting the compiler's errors and warnings, each tied to a place in a source file."""

from __future__ import annotations

from posplan.compiler.program import Origin
from posplan.dsl.ast import Span
from posplan.dsl.source import Source
from posplan.errors import Diagnostic


class Reporter:
    """Gathers diagnostics for one compilation; ``source`` is the file being compiled."""

    def __init__(self) -> None:
        self.diagnostics: list[Diagnostic] = []
        self.source = Source("<none>", "")

    def error(self, code: str, message: str, span: Span, hint: str | None = None) -> None:
        self.diagnostics.append(self.source.diagnostic("error", code, message, span, hint=hint))

    def warning(self, code: str, message: str, span: Span, hint: str | None = None) -> None:
        self.diagnostics.append(self.source.diagnostic("warning", code, message, span, hint=hint))

    def origin(self, span: Span) -> Origin:
        return Origin(self.source.path, span.line, span.column)

    @property
    def failed(self) -> bool:
        return any(d.severity == "error" for d in self.diagnostics)
