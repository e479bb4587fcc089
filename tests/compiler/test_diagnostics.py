"""Diagnostics for broken input: each file in ``tests/data/broken`` holds one mistake, and
each test asserts the diagnostic's code, message, hint and position, and how it renders.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.rendering import assert_renders

from posplan.cli.main import main
from posplan.compiler.compile import check_rules, compile_rules
from posplan.compiler.terms import Struct
from posplan.errors import Diagnostic, SourceError

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "examples" / "paper_rules" / "paper.rules"


def test_caret_marks_the_whole_token():
    """A multi-character name is underlined along its length."""
    diag = compile_error("p :- missing_thing.\n")
    assert diag.code == "unknown-predicate"
    assert (diag.line, diag.column, diag.width) == (1, 6, len("missing_thing"))
    caret = diag.render().splitlines()[2]
    assert caret.endswith(" ^" + "~" * (len("missing_thing") - 1))


def compile_error(text: str) -> Diagnostic:
    with pytest.raises(SourceError) as info:
        compile_rules(texts=[("mem.rules", text)], use_cache=False)
    return info.value.errors[0]


# --- imports -----------------------------------------------------------------------------


def test_import_cycle_names_the_cycle(broken_dir, only_error):
    diag = only_error(broken_dir / "import_cycle" / "a.rules")
    assert diag.code == "import-cycle"
    assert "import cycle: a.rules → b.rules → c.rules → a.rules" in diag.message
    assert "third file" in diag.hint
    # Reported at the import that closes the cycle.
    assert diag.path.endswith("c.rules")
    assert (diag.line, diag.column) == (2, 8)
    assert_renders(diag, broken_dir / "import_cycle" / "c.rules")


def test_missing_import_by_name_suggests_a_close_file(broken_dir, only_error):
    path = broken_dir / "missing_import" / "main.rules"
    diag = only_error(path)
    assert diag.code == "missing-import"
    assert "cannot find `helper.rules` to import; looked in the standard library" in diag.message
    assert diag.hint == "did you mean `import helpers.`?"
    assert (diag.line, diag.column) == (2, 8)
    assert_renders(diag, path)


def test_missing_import_by_relative_path_looks_only_beside_the_file(broken_dir, only_error):
    path = broken_dir / "missing_import" / "by_path.rules"
    diag = only_error(path)
    assert diag.code == "missing-import"
    assert "cannot find `./sub/gone.rules`" in diag.message
    assert "standard library" not in diag.message
    assert "check the path" in diag.hint
    assert (diag.line, diag.column) == (2, 8)


def test_syntax_error_in_an_imported_file_names_that_file(tmp_path, only_error):
    (tmp_path / "lib.rules").write_text("p(a)\nq(b).\n", encoding="utf-8")
    main_file = tmp_path / "main.rules"
    main_file.write_text("import lib.\nr :- p(a).\n", encoding="utf-8")
    diag = only_error(main_file)
    assert diag.code == "unterminated-clause"
    assert diag.path == str(tmp_path / "lib.rules")
    assert (diag.line, diag.column) == (1, 5)


# --- through the command line ------------------------------------------------------------


def test_cli_check_reports_an_import_cycle(broken_dir, capsys):
    assert main(["check", str(broken_dir / "import_cycle" / "a.rules")]) == 2
    out, err = capsys.readouterr()
    assert "error: import cycle: a.rules → b.rules → c.rules → a.rules" in err
    assert "Traceback" not in out + err


def test_cli_check_json(broken_dir, capsys):
    path = broken_dir / "unknown_goal.rules"
    assert main(["check", "--json", str(path)]) == 2
    out, err = capsys.readouterr()
    (entry,) = json.loads(out)
    assert entry["code"] == "unknown-goal"
    assert (entry["line"], entry["column"]) == (2, 17)
    assert entry["hint"] == "did you mean `positioned-at`?"
    assert "Traceback" not in out + err


def test_cli_check_missing_file(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nowhere.rules")]) == 2
    out, err = capsys.readouterr()
    assert "nowhere.rules: no such file" in err
    assert "Traceback" not in out + err


def test_cli_check_paper_rules_warns_and_succeeds(capsys):
    assert main(["check", str(PAPER)]) == 0
    out, err = capsys.readouterr()
    assert f"{PAPER}:20:20: warning: the arguments of `within-horizontal-reach/2`" in err
    assert "1 warning(s)" in out
    assert "Traceback" not in out + err


# --- robustness --------------------------------------------------------------------------


def test_every_prefix_of_the_paper_rules_gives_a_diagnostic_not_a_crash():
    """Cutting the file anywhere leaves broken text; each cut must give a positioned
    diagnostic (never a Lark exception or an IndexError from the error describer).
    """
    from posplan.dsl.parser import parse_text

    text = PAPER.read_text(encoding="utf-8")
    lines = text.splitlines()
    for end in range(0, len(text), 3):
        try:
            parse_text(text[:end] + "\n(", "cut.rules")
        except SourceError as exc:
            for diag in exc.diagnostics:  # the parser reads on after an error
                assert 1 <= diag.line <= len(lines) + 1
                assert diag.column >= 1
                assert diag.render().startswith(f"cut.rules:{diag.line}:{diag.column}: error: ")
        else:
            raise AssertionError(f"parsed although broken at {end}")


@pytest.mark.parametrize("insert", [")", "]", "(", "[", "'", '"', ".", ",", "!", ";", "/*", "->"])
def test_mutated_paper_rules_give_positioned_diagnostics(insert):
    from posplan.dsl.parser import parse_text

    text = PAPER.read_text(encoding="utf-8")
    for pos in range(0, len(text), 11):
        mutated = text[:pos] + insert + text[pos:]
        try:
            parse_text(mutated, "m.rules")
        except SourceError as exc:
            for diag in exc.diagnostics:
                assert diag.code and diag.message
                assert diag.source_line == mutated.splitlines()[diag.line - 1]
                assert 1 <= diag.column <= len(diag.source_line) + 1


def test_a_term_nested_too_deeply_is_a_diagnostic_reported_once():
    deep = "f(" * 600 + "a" + ")" * 600
    result = check_rules(texts=[("t.rules", f"no prelude.\np({deep}).\nq(1).\n")], use_cache=False)
    (error,) = result.errors
    assert error.code == "too-deep"
    assert (error.line, error.column) == (2, 1)


def test_a_long_list_compiles_and_round_trips_through_json(tmp_path):
    items = ", ".join(str(i) for i in range(3000))
    path = tmp_path / "long.rules"
    path.write_text(f"no prelude.\nbig([{items}]).\n", encoding="utf-8")
    out = tmp_path / "long.json"
    assert main(["compile", str(path), "-o", str(out)]) == 0
    data = json.loads(out.read_text(encoding="utf-8"))
    (clause,) = data["clauses"]
    assert len(clause["head"]["args"][0]["list"]) == 3000
    assert clause["head"]["args"][0]["tail"] == "[]"


def test_a_duplicate_task_is_an_error():
    text = "task t(A): ?goal-position-of(A, _P).\ntask t(B): ?goal-position-of(B, _Q).\n"
    (error,) = check_rules(texts=[("t.rules", text)], use_cache=False).errors
    assert error.code == "duplicate-task"
    assert "already defined at t.rules:1:1" in error.message
    assert (error.line, error.column) == (2, 6)


def test_an_unreadable_import_is_reported_at_the_import(tmp_path):
    (tmp_path / "bad.rules").write_bytes(b"p(\xff).\n")
    main_file = tmp_path / "main.rules"
    main_file.write_text('no prelude.\nimport "./bad.rules".\n', encoding="utf-8")
    result = check_rules([main_file], use_cache=False)
    (error,) = result.errors
    assert error.code == "unreadable-import"
    assert "not UTF-8 text" in error.message
    assert (error.line, error.column) == (2, 8)


def test_a_byte_order_mark_is_not_part_of_the_text(tmp_path):
    path = tmp_path / "bom.rules"
    path.write_bytes(b"\xef\xbb\xbfno prelude.\np(a).\n")
    program = compile_rules([path], use_cache=False)
    assert [c.head for c in program.clauses] == [Struct("p", ("a",))]


@pytest.mark.parametrize(
    ("text", "column"),
    [("'$neg1'.\np :- \\+ (a, b).\na.\nb.\n", 1), ("p :- '$neg1'.\n", 6)],
)
def test_dollar_names_are_reserved(text, column):
    (error,) = check_rules(texts=[("t.rules", "no prelude.\n" + text)], use_cache=False).errors
    assert error.code == "reserved-name"
    assert "names that begin with `$` are posplan's own" in error.message
    assert (error.line, error.column) == (2, column)


def test_a_part_path_is_not_a_goal():
    (error,) = check_rules(texts=[("t.rules", "q(Ag) :- Ag.eyes.\n")], use_cache=False).errors
    assert (error.code, error.message) == ("not-callable", "a part path is not a goal")


@pytest.mark.parametrize(
    ("text", "code", "message", "column"),
    [
        (
            "relation f(X: agent): a => b.",
            "unexpected-body",
            "`relation` declaration has no body",
            23,
        ),
        (
            "rule r [comfort = 1, comfort = 2]: a => b.\na.",
            "duplicate-meta",
            "`comfort` is given twice",
            22,
        ),
        (
            "relation g(X: agent, X: agent).",
            "duplicate-parameter",
            "the parameter `X` is named twice",
            22,
        ),
    ],
)
def test_what_the_grammar_allows_but_a_declaration_does_not_mean(text, code, message, column):
    (error,) = check_rules(texts=[("t.rules", text)], use_cache=False).errors
    assert (error.code, error.line, error.column) == (code, 1, column)
    assert message in error.message


def test_the_parser_reads_on_after_a_syntax_error():
    from posplan.dsl.parser import parse_text

    text = "p(a.\nq(b) :- .\nok(1).\nr(c\ns(d) :- !.\nt(e).\n"
    with pytest.raises(SourceError) as info:
        parse_text(text, "m.rules")
    found = [(d.code, d.line, d.column) for d in info.value.diagnostics]
    assert found == [("unclosed-bracket", 1, 2), ("syntax", 2, 9), ("syntax", 5, 1)]
    assert info.value.diagnostics[1].source_line == "q(b) :- ."


def test_syntax_errors_stop_at_the_limit():
    from posplan.dsl.parser import MAX_SYNTAX_ERRORS, parse_text

    with pytest.raises(SourceError) as info:
        parse_text("p(.\n" * (MAX_SYNTAX_ERRORS + 5), "m.rules")
    assert len(info.value.diagnostics) == MAX_SYNTAX_ERRORS


def test_an_unknown_part_in_a_primitive_property_is_an_error():
    text = "primitive poke(Ag: agent) [part = Ag.fingr]: initiates poked(Ag).\n"
    (error,) = check_rules(texts=[("t.rules", text)], use_cache=False).errors
    assert error.code == "unknown-part"
    assert (error.line, error.column) == (1, 38)
