"""The Python example in docs/planning.md prints what the page says it prints (word for
word, numbers to within 0.02 of their unit, since the positioner's last digits may move)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "planning.md"
NUMBER = re.compile(r"-?\d+\.\d+|-?\d+")


def examples() -> list[tuple[str, str]]:
    text = PAGE.read_text(encoding="utf-8")
    block = r"((?:(?!```).)*)"
    pattern = re.compile(rf"```python\n{block}```\s*\n\s*prints\s*\n\s*```text\n{block}```", re.S)
    return [(m.group(1), m.group(2)) for m in pattern.finditer(text)]


def test_the_page_has_a_runnable_example() -> None:
    assert examples(), "docs/planning.md lost its example"


@pytest.mark.parametrize("code, expected", examples())
def test_the_example_prints_what_the_page_says(code, expected, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(PAGE), "exec"), {})
    got, want = out.getvalue().strip(), expected.strip()
    assert NUMBER.sub("#", got) == NUMBER.sub("#", want), got
    for a, b in zip(NUMBER.findall(got), NUMBER.findall(want)):
        assert float(a) == pytest.approx(float(b), abs=0.02), got
