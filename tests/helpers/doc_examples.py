"""The runnable examples of a documentation page: each ```python block followed by "prints"
and a ```text block, as (code, expected output) pairs, and the lines where what the code
prints differs from the page (word for word, numbers within a tolerance: the positioners'
last digits may move)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

NUMBER = re.compile(r"-?\d+\.\d+|-?\d+")
_BLOCK = r"((?:(?!```).)*)"
_EXAMPLE = re.compile(rf"```python\n{_BLOCK}```\s*\n\s*prints\s*\n\s*```text\n{_BLOCK}```", re.S)


def page_examples(page: Path) -> list[tuple[str, str]]:
    return [(m.group(1), m.group(2)) for m in _EXAMPLE.finditer(page.read_text("utf-8"))]


def mismatches(page: Path, code: str, expected: str, tolerance: float) -> list[str]:
    """Run ``code`` and compare what it prints with ``expected``, line by line: the lines
    that differ (other words, or a number off by more than ``tolerance``), empty if none.
    """
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(page), "exec"), {})
    got_lines, want_lines = out.getvalue().splitlines(), expected.rstrip("\n").splitlines()
    if len(got_lines) != len(want_lines):
        return [f"{len(got_lines)} lines printed, {len(want_lines)} on the page:\n{out.getvalue()}"]
    bad = []
    for got, want in zip(got_lines, want_lines):
        same_words = NUMBER.sub("#", got).split() == NUMBER.sub("#", want).split()
        close = all(float(g) == pytest.approx(float(w), abs=tolerance)
                    for g, w in zip(NUMBER.findall(got), NUMBER.findall(want)))  # fmt: skip
        if not (same_words and close):
            bad.append(f"printed {got!r}, the page has {want!r}")
    return bad
