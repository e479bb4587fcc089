"""The ``posplan query`` sessions shown in the README and docs/planner.md print what they
say: each ``$ posplan query ...`` line is run, and its output must be the lines under it (an
``$ echo $?`` line after it states the exit code).
"""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from posplan.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", ROOT / "docs" / "planner.md"]


def sessions(path: Path) -> list[tuple[list[str], list[str], int | None]]:
    """``(argv, expected output lines, expected exit code or None)`` for each session."""
    out: list[tuple[list[str], list[str], int | None]] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("$ posplan query "):
            argv = shlex.split(line[2:])[1:]
            expected: list[str] = []
            code = None
            i += 1
            while (
                i < len(lines) and not lines[i].startswith("$") and not lines[i].startswith("```")
            ):
                expected.append(lines[i])
                i += 1
            if i + 1 < len(lines) and lines[i] == "$ echo $?":
                code = int(lines[i + 1])
                i += 2
            out.append((argv, expected, code))
            continue
        i += 1
    return out


CASES = [(doc.name, *s) for doc in DOCS for s in sessions(doc)]


def test_the_docs_show_query_sessions():
    assert len(CASES) >= 3


@pytest.mark.parametrize(("doc", "argv", "expected", "code"), CASES)
def test_a_documented_query_prints_what_the_docs_say(
    doc, argv, expected, code, capsys, monkeypatch
):
    monkeypatch.chdir(ROOT)
    status = main(argv)
    assert capsys.readouterr().out.splitlines() == expected, f"{doc}: {argv}"
    if code is not None:
        assert status == code
    else:
        assert status == 0
