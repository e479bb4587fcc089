"""The Python examples in docs/solvers.md print what the page says they print.

Each ```python block followed by "prints" and a ```text block is run; its output must match
the text word for word, numbers to within 2 mm (or 2 × 10⁻³ of whatever unit they carry),
since the positioners' last digits may move when their numerics improve.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "solvers.md"
NUMBER = re.compile(r"-?\d+\.\d+|-?\d+")


def examples() -> list[tuple[str, str]]:
    text = PAGE.read_text(encoding="utf-8")
    block = r"((?:(?!```).)*)"
    pattern = re.compile(rf"```python\n{block}```\s*\n\s*prints\s*\n\s*```text\n{block}```", re.S)
    return [(m.group(1), m.group(2)) for m in pattern.finditer(text)]


def test_the_page_has_a_runnable_example() -> None:
    assert examples(), "docs/solvers.md lost its example"


@pytest.mark.parametrize(("code", "expected"), examples())
def test_example_prints_what_the_page_shows(code: str, expected: str) -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(PAGE), "exec"), {})
    got_lines, want_lines = out.getvalue().splitlines(), expected.rstrip("\n").splitlines()
    assert len(got_lines) == len(want_lines), out.getvalue()
    for got, want in zip(got_lines, want_lines):
        assert NUMBER.sub("#", got).split() == NUMBER.sub("#", want).split(), (got, want)
        for g, w in zip(NUMBER.findall(got), NUMBER.findall(want)):
            assert float(g) == pytest.approx(float(w), abs=2e-3), (got, want)
