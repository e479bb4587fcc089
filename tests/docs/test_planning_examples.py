"""The Python example in docs/planning.md prints what the page says it prints (word for
word, numbers to within 0.02 of their unit, since the positioner's last digits may move)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.doc_examples import mismatches, page_examples

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "planning.md"


def test_the_page_has_a_runnable_example() -> None:
    assert page_examples(PAGE), "docs/planning.md lost its example"


@pytest.mark.parametrize(("code", "expected"), page_examples(PAGE))
def test_the_example_prints_what_the_page_says(code, expected, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)  # the example names the task file from the project's root
    assert mismatches(PAGE, code, expected, 0.02) == []
