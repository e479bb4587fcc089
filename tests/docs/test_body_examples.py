"""The ``posplan body`` sessions in docs/body.md print what they say: every line shown (the
``...`` lines stand for the ones left out) appears in the real output, in the same order.
"""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from posplan.cli.main import main

PAGE = Path(__file__).resolve().parents[2] / "docs" / "body.md"


def sessions() -> list[tuple[list[str], list[str]]]:
    out, lines, i = [], PAGE.read_text(encoding="utf-8").splitlines(), 0
    while i < len(lines):
        if lines[i].startswith("$ posplan body"):
            argv = shlex.split(lines[i][2:])[1:]
            shown = []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                shown.append(lines[i])
                i += 1
            out.append((argv, shown))
        i += 1
    return out


def test_the_page_shows_sessions() -> None:
    assert len(sessions()) >= 2


@pytest.mark.parametrize(("argv", "shown"), sessions())
def test_session_prints_what_the_page_shows(argv, shown, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # the picture goes to the current folder
    main(argv)
    printed = capsys.readouterr()
    output = (printed.out + printed.err).splitlines()
    position = 0
    for line in (s for s in shown if s.strip() != "..."):
        while position < len(output) and output[position].rstrip() != line.rstrip():
            position += 1
        assert position < len(output), f"not printed (in this order): {line!r}"
        position += 1
