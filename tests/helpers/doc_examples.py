"""The runnable examples of a documentation page: each ```python block followed by "prints"
and a ```text block, as (code, expected output) pairs, and a check that the code prints it
word for word, numbers within a tolerance (the positioners' last digits may move)."""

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


def check_prints(page: Path, code: str, expected: str, tolerance: float) -> None:
    """Run ``code`` and compare what it prints with ``expected``, line by line."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(page), "exec"), {})
    got_lines, want_lines = out.getvalue().splitlines(), expected.rstrip("\n").splitlines()
    assert len(got_lines) == len(want_lines), out.getvalue()
    for got, want in zip(got_lines, want_lines):
        assert NUMBER.sub("#", got).split() == NUMBER.sub("#", want).split(), (got, want)
        for g, w in zip(NUMBER.findall(got), NUMBER.findall(want)):
            assert float(g) == pytest.approx(float(w), abs=tolerance), (got, want)
