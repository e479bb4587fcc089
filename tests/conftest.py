"""Shared fixtures: every test parses afresh, and finds the test data by name."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(autouse=True)
def no_parse_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    """Keep the on-disk parse cache out of every test: a stale entry must not hide a parser
    change, and tests must not write into the user's cache folder.
    """
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")


@pytest.fixture
def broken_dir() -> Path:
    """``tests/data/broken``: one mistake per file (or per folder, for imports)."""
    return DATA / "broken"


@pytest.fixture
def good_dir() -> Path:
    """``tests/data/good``: files that compile."""
    return DATA / "good"
