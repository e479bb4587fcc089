"""Fixtures of the command-line tests."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.query_runner import PROGRAM


@pytest.fixture(scope="module")
def fixed_program(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fuzz") / "fixed.rules"
    path.write_text(PROGRAM, encoding="utf-8")
    return path
