"""The house's files as the formatter lays them out (STYLE.md habit 1): no line packing.

``ruff format --check`` (the README's test command) keeps the layout the formatter's; these
checks keep the formatter from being switched off to pack code under the file limit: at most
:data:`MAX_FMT_SKIPS` ``# fmt: skip`` markers in the package (for tables whose column
alignment carries meaning), no ``# fmt: off`` regions, and every module under
:data:`MAX_LINES` lines, so that a file holds one concept.
"""

from __future__ import annotations

import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "posplan"

#: Markers allowed in the whole package: aligned tables only.
MAX_FMT_SKIPS = 20

#: "Under about 400 lines": a file a little over is a file that holds one concept at length.
MAX_LINES = 420

SKIP = re.compile(r"#\s*fmt:\s*skip\b")
OFF = re.compile(r"#\s*fmt:\s*off\b")


def sources() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def test_the_formatter_is_skipped_only_for_a_few_aligned_tables():
    places = [
        f"{path.relative_to(PACKAGE.parent)}:{n}"
        for path in sources()
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if SKIP.search(line)
    ]
    assert len(places) <= MAX_FMT_SKIPS, "too many `# fmt: skip`:\n" + "\n".join(places)


def test_no_region_turns_the_formatter_off():
    places = [
        f"{path.relative_to(PACKAGE.parent)}:{n}"
        for path in sources()
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if OFF.search(line)
    ]
    assert not places, "`# fmt: off` regions:\n" + "\n".join(places)


def test_every_module_is_short_enough_to_read_in_one_sitting():
    long = {
        str(path.relative_to(PACKAGE.parent)): count
        for path in sources()
        if (count := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_the_markers_are_found_however_they_are_spaced():
    # the cap is only as good as the pattern: the spellings ruff accepts must all count
    for line in ["x = 1  # fmt: skip", "x = 1 #fmt:skip", "x = (1,)  #  fmt:  skip"]:
        assert SKIP.search(line), line
    assert not SKIP.search("x = 1  # fmt: skipped nothing")
