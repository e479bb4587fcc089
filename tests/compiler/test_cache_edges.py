"""The compile cache at its edges: large programs compiled afresh, integers of any size,
and entries that are not regular files (DESIGN.md §11: nothing read from a cache can hang
or crash a command)."""

from __future__ import annotations

import os

import posplan.compiler.cache as cache
from posplan.compiler.compile import check_rules
from posplan.compiler.imports import stdlib_dir
from posplan.compiler.json_io import program_to_json


def entries(folder, kind: str) -> list:
    return sorted(folder.glob(f"*.{kind}.json"))


def test_a_large_file_is_compiled_afresh_not_cached(cache_dir, tmp_path, monkeypatch):
    # Past the limit, reading the entry back would cost more than compiling (benchmarks/facts.py).
    prelude = (stdlib_dir() / "prelude.rules").read_text(encoding="utf-8")
    monkeypatch.setattr(cache, "CACHED_TEXT_LIMIT", len(prelude) + 100)
    big = tmp_path / "facts.rules"
    big.write_text("".join(f"edge(n{i}, n{i + 1}).\n" for i in range(600)), encoding="utf-8")
    assert len(big.read_text()) > cache.CACHED_TEXT_LIMIT
    assert check_rules([big]).program is not None
    # The prelude it imports is cached alone; the big file and the program are not.
    assert len(entries(cache_dir, "ast")) == 1 and entries(cache_dir, "program") == []
    small = tmp_path / "small.rules"
    small.write_text("edge(a, b).\n", encoding="utf-8")
    assert check_rules([small]).program is not None
    # The small file and the prelude it imports, and their program (just under the limit).
    assert len(entries(cache_dir, "ast")) == 2 and len(entries(cache_dir, "program")) == 1


def test_an_integer_of_400_digits_reads_back_from_the_cache(cache_dir, tmp_path):
    rules = tmp_path / "big.rules"
    rules.write_text(f"big({'9' * 400}).\n", encoding="utf-8")
    first = check_rules([rules])
    assert first.program is not None and len(entries(cache_dir, "ast")) == 2
    again = check_rules([rules])  # from the cache: the same program, no OverflowError
    assert again.program is not None
    assert program_to_json(again.program)["clauses"] == program_to_json(first.program)["clauses"]


def test_a_fifo_in_place_of_an_entry_is_skipped_not_waited_on(cache_dir, tmp_path):
    rules_file = tmp_path / "family.rules"
    rules_file.write_text("parent(tom, bob).\n", encoding="utf-8")
    assert check_rules([rules_file]).program is not None
    for entry in entries(cache_dir, "ast") + entries(cache_dir, "program"):
        entry.unlink()
        os.mkfifo(entry)
    # Opening a FIFO for reading would block until a writer came: the entry is a miss.
    assert check_rules([rules_file]).program is not None
