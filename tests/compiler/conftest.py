"""Fixtures of the compiler's tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from posplan.compiler.compile import check_rules
from posplan.errors import Diagnostic


@pytest.fixture
def cache_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.delenv("POSPLAN_NO_CACHE", raising=False)
    monkeypatch.setenv("POSPLAN_CACHE_DIR", str(folder))
    return folder


@pytest.fixture
def only_error() -> Callable[[Path], Diagnostic]:
    """``only_error(path)``: the one error that checking the rule file ``path`` reports."""

    def only_error(path: Path) -> Diagnostic:
        result = check_rules([path], use_cache=False)
        assert result.program is None
        assert len(result.errors) == 1, [d.render() for d in result.errors]
        return result.errors[0]

    return only_error
