"""Checking how a diagnostic renders: header, source line, caret, help."""

from __future__ import annotations

from pathlib import Path

from posplan.errors import Diagnostic


def assert_renders(diag: Diagnostic, path: Path) -> None:
    """The header names the place; the source line is shown with a caret under the column."""
    header, shown, caret, *rest = diag.render().splitlines()
    assert header == f"{diag.path}:{diag.line}:{diag.column}: {diag.severity}: {diag.message}"
    line_text = path.read_text(encoding="utf-8").splitlines()[diag.line - 1]
    assert diag.source_line == line_text
    assert shown == f"{diag.line:>5} | {line_text}"
    gutter = len(f"{diag.line:>5} | ")
    assert caret.index("^") == gutter + diag.column - 1
    assert set(caret[gutter:].strip()) <= {"^", "~"}
    if diag.hint:
        assert rest[-1] == f"      = help: {diag.hint}"
