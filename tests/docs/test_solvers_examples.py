"""The Python examples in docs/solvers.md print what the page says they print.

Each ```python block followed by "prints" and a ```text block is run; its output must match
the text word for word, numbers to within 2 mm (or 2 × 10⁻³ of whatever unit they carry),
since the positioners' last digits may move when their numerics improve.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.doc_examples import mismatches, page_examples

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "solvers.md"


def examples() -> list[tuple[str, str]]:
    return page_examples(PAGE)


def test_the_page_has_a_runnable_example() -> None:
    assert examples(), "docs/solvers.md lost its example"


@pytest.mark.parametrize(("code", "expected"), examples())
def test_example_prints_what_the_page_shows(code: str, expected: str) -> None:
    assert mismatches(PAGE, code, expected, 2e-3) == []
