"""Shared fixtures: every test parses afresh, and finds the test data by name."""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(autouse=True)
def no_parse_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    """Keep the on-disk parse cache out of every test: a stale entry must not hide a parser
    change, and tests must not write into the user's cache folder.
    """
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")


@pytest.fixture(autouse=True, scope="module")
def plugin_registry_left_clean() -> Iterator[None]:
    """Each test module leaves the plug-in registry empty: planning a task registers the
    world's relations (building an environment does), which later modules that compile
    without them must not see.
    """
    yield
    from posplan.plugins import plugins

    plugins.reset()


@pytest.fixture
def broken_dir() -> Path:
    """``tests/data/broken``: one mistake per file (or per folder, for imports)."""
    return DATA / "broken"


@pytest.fixture
def good_dir() -> Path:
    """``tests/data/good``: files that compile."""
    return DATA / "good"


@pytest.fixture
def write(tmp_path: Path) -> Callable[[str, str], Path]:
    """``write(name, text)``: a file of that text in the test's own folder."""

    def write(name: str, text: str) -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture
def keep_recursion_limit() -> Iterator[None]:
    """The engine raises the interpreter's recursion limit; keep it from leaking into
    the tests that rely on the default one to meet deep terms.
    """
    limit = sys.getrecursionlimit()
    yield
    sys.setrecursionlimit(limit)


@pytest.fixture(scope="session")
def swipl() -> str:
    """The ``swipl`` command: required in CI, where `.ci/run` installs it."""
    path = shutil.which("swipl")
    if path is None:
        if os.environ.get("CI"):
            pytest.fail("swipl (SWI-Prolog) is required in CI for the tests against it")
        pytest.skip("swipl (SWI-Prolog) is not installed; the tests against it do not run")
    return path
