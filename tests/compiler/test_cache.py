"""The on-disk cache: parsed files and linked programs, keyed by content hash, stored as
plain JSON that is checked on the way back (nothing in the cache folder can run code), in a
folder only the user may write to.
"""

from __future__ import annotations

import json
import os
import pickle
import stat
from pathlib import Path

import pytest

import posplan.compiler.cache as cache
import posplan.compiler.compile as compile_module
from posplan.compiler.compile import check_rules
from posplan.compiler.json_io import program_from_json, program_to_json
from posplan.dsl.parser import parse_source

RULES = """\
relation near(A: agent, B: object).
parent(tom, bob).
grandparent(X, Z) :- parent(X, Y), parent(Y, Z).
rule reach_far [comfort = 2]:
    ?near(Ag, Obj),
    achieve(Ag, positioned-at(Ag.right_hand, Obj), [T1, T2])
    => achieve(Ag, holding(Ag, Ag.right_hand, Obj), [T1, T2]).
"""
WITH_WARNING = "lonely(X, Y) :- parent(X, X).\nparent(a, a).\n"


@pytest.fixture
def rules_file(tmp_path: Path) -> Path:
    path = tmp_path / "reach.rules"
    path.write_text(RULES, encoding="utf-8")
    return path


def entries(folder: Path, kind: str) -> list[Path]:
    return sorted(folder.glob(f"*.{kind}.json"))


def forbid(monkeypatch: pytest.MonkeyPatch, module, name: str) -> None:
    def fail(*args, **kwargs):
        raise AssertionError(f"{name} was called: the cache was not used")

    monkeypatch.setattr(module, name, fail)


def test_first_compile_writes_one_ast_per_file_and_one_program(cache_dir, rules_file):
    result = check_rules([rules_file])
    assert result.program is not None
    assert result.diagnostics == ()
    # The file and the prelude it imports; the program of the two together.
    assert len(entries(cache_dir, "ast")) == 2
    assert len(entries(cache_dir, "program")) == 1
    assert not list(cache_dir.glob("*.tmp"))


def test_second_compile_reads_the_cache_without_parsing_or_linking(
    cache_dir, rules_file, monkeypatch
):
    first = check_rules([rules_file])
    forbid(monkeypatch, cache, "parse_source")
    forbid(monkeypatch, compile_module, "link")
    second = check_rules([rules_file])
    assert second.program == first.program
    assert second.diagnostics == first.diagnostics
    assert [c.name for c in second.program.clauses if c.name] == ["reach_far"]
    assert second.program.index.keys() == first.program.index.keys()


def test_cached_ast_is_used_when_the_program_entry_is_gone(cache_dir, rules_file, monkeypatch):
    first = check_rules([rules_file])
    for entry in entries(cache_dir, "program"):
        entry.unlink()
    forbid(monkeypatch, cache, "parse_source")
    second = check_rules([rules_file])
    assert second.program == first.program
    assert len(entries(cache_dir, "program")) == 1


def test_modified_file_misses(cache_dir, rules_file):
    check_rules([rules_file])
    asts, programs = entries(cache_dir, "ast"), entries(cache_dir, "program")
    rules_file.write_text(RULES + "parent(bob, ann).\n", encoding="utf-8")
    result = check_rules([rules_file])
    facts = [c for c in result.program.clauses if c.key == "parent/2"]
    assert [c.head.args for c in facts] == [("tom", "bob"), ("bob", "ann")]
    # One new parse (the prelude's entry is reused) and one new program.
    assert len(entries(cache_dir, "ast")) == len(asts) + 1
    assert len(entries(cache_dir, "program")) == len(programs) + 1


def test_renamed_file_misses_so_messages_name_the_new_file(cache_dir, tmp_path):
    old = tmp_path / "old.rules"
    old.write_text(WITH_WARNING, encoding="utf-8")
    (warning,) = check_rules([old]).diagnostics
    assert warning.path == str(old)
    new = tmp_path / "new.rules"
    new.write_text(WITH_WARNING, encoding="utf-8")
    (warning,) = check_rules([new]).diagnostics
    assert (warning.path, warning.line, warning.column) == (str(new), 1, 11)


def test_warnings_come_back_from_a_cached_program(cache_dir, tmp_path, monkeypatch):
    path = tmp_path / "warn.rules"
    path.write_text(WITH_WARNING, encoding="utf-8")
    first = check_rules([path])
    assert [(d.severity, d.code, d.line, d.column) for d in first.diagnostics] == [
        ("warning", "singleton", 1, 11)
    ]
    forbid(monkeypatch, compile_module, "link")
    second = check_rules([path])
    assert second.diagnostics == first.diagnostics
    assert second.diagnostics[0].render() == first.diagnostics[0].render()


def test_programs_with_errors_are_not_cached(cache_dir, tmp_path):
    path = tmp_path / "bad.rules"
    path.write_text("p(X) :- unknown_thing(X).\n", encoding="utf-8")
    for _ in range(2):
        result = check_rules([path])
        assert result.program is None
        (error,) = result.errors
        assert (error.code, error.line, error.column) == ("unknown-predicate", 1, 9)
    assert entries(cache_dir, "program") == []
    assert len(entries(cache_dir, "ast")) == 2  # the file parses; only linking fails


def test_syntax_errors_are_not_cached(cache_dir, tmp_path):
    path = tmp_path / "bad.rules"
    path.write_text("p(a.\n", encoding="utf-8")
    for _ in range(2):
        (error,) = check_rules([path]).errors
        assert (error.path, error.line, error.column) == (str(path), 1, 2)
        assert error.message == "this `(` is not closed: the clause ends first, at 1:4"
    assert entries(cache_dir, "ast") == []
    assert entries(cache_dir, "program") == []


@pytest.mark.parametrize(
    "garbage",
    [b"", b"not json", b'{"format": "posplan-cache-3", "tree": [', b"[1, 2]", b"\xff\xfe"],
    ids=["empty", "text", "truncated", "not-an-object", "not-utf8"],
)
def test_corrupt_entries_are_ignored_and_rewritten(cache_dir, rules_file, garbage):
    first = check_rules([rules_file])
    written = entries(cache_dir, "ast") + entries(cache_dir, "program")
    for entry in written:
        entry.write_bytes(garbage)
    second = check_rules([rules_file])
    assert second.program == first.program
    assert second.diagnostics == first.diagnostics
    for entry in written:
        assert json.loads(entry.read_text("utf-8"))["format"] == "posplan-cache-3"


def test_entry_of_the_wrong_shape_is_ignored(cache_dir, rules_file):
    first = check_rules([rules_file])
    for entry in entries(cache_dir, "ast") + entries(cache_dir, "program"):
        wrong = {"format": "posplan-cache-3", "tree": ["Atom", "x"], "program": {"not": 1}}
        entry.write_text(json.dumps(wrong), "utf-8")
    assert check_rules([rules_file]).program == first.program


class Planted:
    """A pickle that, when loaded, creates the file ``SENTINEL`` names."""

    def __init__(self, sentinel: Path) -> None:
        self.sentinel = sentinel

    def __reduce__(self):
        return (os.system, (f"touch {self.sentinel}",))


def test_a_planted_pickle_is_never_loaded(cache_dir, rules_file, tmp_path):
    """A pickle, at the very names the entries have and at the names the pickle cache of
    earlier versions used, is ignored: loading it would create the sentinel file.
    """
    sentinel = tmp_path / "SENTINEL"
    payload = pickle.dumps(Planted(sentinel))
    first = check_rules([rules_file])
    for entry in entries(cache_dir, "ast") + entries(cache_dir, "program"):
        entry.write_bytes(payload)
        entry.with_suffix("").write_bytes(payload)  # `<key>.ast`, `<key>.program`
    second = check_rules([rules_file])
    assert second.program == first.program
    assert not sentinel.exists()
    pickle.loads(payload)  # the payload is live: the test would see it run
    assert sentinel.exists()


def test_a_planted_program_is_checked_like_any_program_file(cache_dir, rules_file, tmp_path):
    """A program entry whose clause has a code payload for a variable slot: the cache's
    program goes through program_from_json's checks, fails them, and is compiled afresh.
    """
    sentinel = tmp_path / "SENTINEL"
    first = check_rules([rules_file])
    (entry,) = entries(cache_dir, "program")
    document = json.loads(entry.read_text("utf-8"))
    clause = next(c for c in document["program"]["clauses"] if c["key"] == "grandparent/2")
    clause["head"]["args"][0] = {"var": f"__import__('os').system('touch {sentinel}')"}
    entry.write_text(json.dumps(document), "utf-8")
    second = check_rules([rules_file])
    assert second.program == first.program
    from posplan.engine.engine import Engine

    answers = list(Engine(second.program).solve_text("grandparent(tom, Z)"))
    assert answers == [] and not sentinel.exists()
    assert json.loads(entry.read_text("utf-8")) != document  # rewritten


def test_the_cache_folder_is_created_private(cache_dir, rules_file):
    check_rules([rules_file])
    assert stat.S_IMODE(cache_dir.stat().st_mode) == 0o700
    for entry in entries(cache_dir, "ast") + entries(cache_dir, "program"):
        assert stat.S_IMODE(entry.stat().st_mode) & 0o077 == 0


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o702], ids=["world", "group", "other"])
def test_a_folder_others_may_write_is_not_used(cache_dir, rules_file, monkeypatch, mode):
    first = check_rules([rules_file])
    cache_dir.chmod(mode)
    forbid(monkeypatch, cache, "_read")
    forbid(monkeypatch, cache, "_write")
    second = check_rules([rules_file])
    assert second.program == first.program
    assert cache.usable_dir() is None


def test_an_entry_others_may_write_is_ignored_and_rewritten(cache_dir, rules_file, monkeypatch):
    first = check_rules([rules_file])
    written = entries(cache_dir, "ast") + entries(cache_dir, "program")
    for entry in written:
        entry.chmod(0o666)
    real_parse = cache.parse_source
    parsed = []
    monkeypatch.setattr(cache, "parse_source", lambda s: parsed.append(s) or real_parse(s))
    assert check_rules([rules_file]).program == first.program
    assert len(parsed) == 2  # both files parsed again, neither entry trusted
    for entry in written:
        assert stat.S_IMODE(entry.stat().st_mode) & 0o077 == 0


def test_entries_of_another_owner_are_ignored(cache_dir, rules_file, monkeypatch):
    first = check_rules([rules_file])
    monkeypatch.setattr(os, "getuid", lambda: os.stat(cache_dir).st_uid + 1)
    assert cache.usable_dir() is None
    assert check_rules([rules_file]).program == first.program
    entry = entries(cache_dir, "program")[0]
    assert not cache._own_and_private(entry.stat())


def test_a_link_in_place_of_an_entry_is_not_followed(cache_dir, rules_file, tmp_path):
    first = check_rules([rules_file])
    (entry,) = entries(cache_dir, "program")
    elsewhere = tmp_path / "elsewhere.json"
    elsewhere.write_bytes(entry.read_bytes())
    entry.unlink()
    entry.symlink_to(elsewhere)
    assert cache._read(entry, lambda d: d) is None
    assert check_rules([rules_file]).program == first.program
    assert not entry.is_symlink()  # replaced by a file of its own


def test_no_cache_env_writes_nothing(cache_dir, rules_file, monkeypatch):
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")
    assert cache.cache_dir() is None
    assert check_rules([rules_file]).program is not None
    assert check_rules([rules_file]).program is not None
    assert not cache_dir.exists()


def test_use_cache_false_writes_nothing(cache_dir, rules_file):
    assert check_rules([rules_file], use_cache=False).program is not None
    assert not cache_dir.exists()


def test_unwritable_cache_folder_is_not_an_error(tmp_path, rules_file, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("", encoding="utf-8")
    monkeypatch.delenv("POSPLAN_NO_CACHE", raising=False)
    monkeypatch.setenv("POSPLAN_CACHE_DIR", str(blocker / "cache"))
    result = check_rules([rules_file])
    assert result.program is not None and result.diagnostics == ()


def test_in_memory_texts_are_cached_by_name_and_text(cache_dir, monkeypatch):
    first = check_rules(texts=[("mem.rules", RULES)])
    forbid(monkeypatch, compile_module, "link")
    assert check_rules(texts=[("mem.rules", RULES)]).program == first.program
    monkeypatch.undo()
    monkeypatch.delenv("POSPLAN_NO_CACHE", raising=False)
    monkeypatch.setenv("POSPLAN_CACHE_DIR", str(cache_dir))
    other = check_rules(texts=[("mem.rules", RULES + "parent(x, y).\n")])
    assert len(other.program.clauses) == len(first.program.clauses) + 1


def test_program_key_depends_on_every_file_and_their_order():
    a = cache.Source("a.rules", "p(a).")
    b = cache.Source("b.rules", "q(b).")
    b2 = cache.Source("b.rules", "q(c).")
    keys = {cache.program_key(s) for s in ([a, b], [b, a], [a, b2], [a])}
    assert len(keys) == 4
    assert cache.program_key([a, b]) == cache.program_key([a, b])


def test_content_key_depends_on_name_and_text():
    keys = {
        cache.content_key(cache.Source(name, text))
        for name, text in [("a.rules", "p."), ("b.rules", "p."), ("a.rules", "q.")]
    }
    assert len(keys) == 3


def test_program_goes_through_its_json_with_its_index():
    program = check_rules(texts=[("t.rules", RULES)], use_cache=False).program
    loaded = program_from_json(json.loads(json.dumps(program_to_json(program))))
    assert loaded == program
    assert dict(loaded.index) == dict(program.index)
    call = program.clauses[-1].head
    assert loaded.candidates(call) == program.candidates(call)
    with pytest.raises(TypeError):
        loaded.index["x"] = None  # still read-only


def test_cached_ast_equals_a_fresh_parse_including_spans(cache_dir, rules_file):
    check_rules([rules_file])
    source = cache.Source(str(rules_file), RULES)
    cached = cache.cached_parse(source)
    fresh = parse_source(source)
    assert cached == fresh
    assert [i.span for i in cached.items] == [i.span for i in fresh.items]


# --- the fast parse whose result the cache stores ------------------------------------------


def deep_spans(node) -> list:
    """Every span in ``node``, depth first (AST equality leaves spans out)."""
    import dataclasses

    out = []
    if dataclasses.is_dataclass(node):
        for f in dataclasses.fields(node):
            value = getattr(node, f.name)
            out.append(value) if f.name == "span" else out.extend(deep_spans(value))
    elif isinstance(node, tuple):
        for item in node:
            out.extend(deep_spans(item))
    return out


@pytest.mark.parametrize(
    "text",
    [
        Path(__file__).parents[2].joinpath("posplan/stdlib_rules/prelude.rules").read_text("utf-8"),
        Path(__file__).parents[2].joinpath("examples/paper_rules/paper.rules").read_text("utf-8"),
        RULES,
        "p(- 1, -1, 2 ^ 3 ^ 4 * 5, 1 mod 2 rem 3 // 4, 'q''x', \"s\\n\", [a | T], A.b).\n"
        "p :- \\+ (a, b), ?not q, not(r), X is 1, X =\\= 2.\r\n:- dynamic p/1, q/2.\n"
        "/* a\n block */ q('é') ⇒ r. % end",
    ],
    ids=["prelude", "paper", "rules", "corners"],
)
def test_fast_driver_builds_what_lark_builds(text):
    from posplan.dsl import lalr_driver
    from posplan.dsl.parser import _parser, _tables

    fast = lalr_driver.parse(_tables(), text)
    lark = _parser().parse(text)
    assert fast == lark
    assert deep_spans(fast) == deep_spans(lark)


def test_fast_driver_hands_syntax_errors_to_lark():
    from posplan.dsl import lalr_driver
    from posplan.dsl.parser import _tables

    for text in ["p(a", "p(a) q.", "p :- ~.", "p(a).q"]:
        with pytest.raises(lalr_driver.Fallback):
            lalr_driver.parse(_tables(), text)
