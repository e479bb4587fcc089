"""Fixtures of the compiler's tests."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def cache_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.delenv("POSPLAN_NO_CACHE", raising=False)
    monkeypatch.setenv("POSPLAN_CACHE_DIR", str(folder))
    return folder
