"""Each file in ``tests/data/broken`` holds one mistake: its one diagnostic's code, message,
hint and position, and how it renders, in the file and through ``posplan check``.
"""

from __future__ import annotations

import pytest
from helpers.rendering import assert_renders

from posplan.cli.main import main

# (file, code, part of the message, part of the hint or None, line, column)
CASES = [
    # --- syntax --------------------------------------------------------------------------
    (
        "unterminated_clause",
        "unterminated-clause",
        "not terminated: expected `.`",
        "the next clause begins on line 2",
        1,
        17,
    ),
    (
        "unterminated_clause_eof",
        "unterminated-clause",
        "unexpected end of file",
        "end every clause with `.`",
        2,
        17,
    ),
    (
        "unclosed_bracket",
        "unclosed-bracket",
        "this `(` is not closed: the clause ends first, at 2:30",
        "close it with `)` before the final `.`",
        2,
        25,
    ),
    (
        "unclosed_bracket_eof",
        "unclosed-bracket",
        "this `[` is never closed: the file ends",
        "close it with `]`",
        2,
        9,
    ),
    (
        "mismatched_bracket",
        "unclosed-bracket",
        "this `)` comes before the `[` opened at 1:6",
        "close the `[` with `]` first",
        1,
        11,
    ),
    ("unmatched_bracket", "unmatched-bracket", "this `)` closes nothing", "remove it", 1, 31),
    (
        "unterminated_quoted_atom",
        "unterminated-quote",
        "quoted name is not closed on its line",
        "add the closing '",
        1,
        10,
    ),
    (
        "unterminated_string",
        "unterminated-quote",
        "string is not closed on its line",
        'add the closing "',
        1,
        12,
    ),
    ("unterminated_comment", "unterminated-comment", "`/*` comment is never closed", "`*/`", 2, 1),
    (
        "bad_path_number",
        "bad-path",
        "a part name must begin with a letter",
        "part right_hand",
        2,
        34,
    ),
    (
        "bad_path_two_parts",
        "bad-path",
        "a part path is an agent and one part",
        "a part of a part",
        2,
        38,
    ),
    (
        "full_stop_without_space",
        "full-stop",
        "must be followed by a space or a new line",
        "joins an agent and its part",
        1,
        17,
    ),
    (
        "cut",
        "unsupported",
        "the cut `!` is not part of the pure Horn subset",
        "separate clauses",
        1,
        24,
    ),
    (
        "disjunction",
        "unsupported",
        "disjunction `;` is not part of the pure Horn subset",
        "its own clause",
        1,
        22,
    ),
    (
        "if_then_else",
        "unsupported",
        "if-then-else `->` is not part of the pure Horn subset",
        "its own clause",
        1,
        22,
    ),
    (
        "unknown_declaration",
        "unknown-declaration",
        "`primitve` does not begin a declaration",
        "did you mean `primitive`?",
        1,
        1,
    ),
    (
        "fact_is_query",
        "bad-head",
        "a fact must be an atom or a compound term",
        "can only appear in a rule body",
        1,
        1,
    ),
    (
        "missing_head",
        "missing-head",
        "rule `lonely` has no head",
        "rule name: conditions => goal",
        1,
        1,
    ),
    ("functor_space", "syntax", "unexpected `(`", "a functor must touch its `(`", 1, 26),
    (
        "neck_and_arrow",
        "syntax",
        "unexpected `=>`",
        "either `head :- body` or `body => head`",
        1,
        32,
    ),
    (
        "missing_comma",
        "syntax",
        "unexpected `ancestor`; expected `,`, `.` (the end of the clause) or an operator",
        "may be missing before `ancestor`",
        1,
        32,
    ),
    ("dynamic_without_arity", "syntax", "expected `/`", "with its arity, e.g. `p/1`", 1, 19),
    # --- names and arities ---------------------------------------------------------------
    (
        "unknown_predicate",
        "unknown-predicate",
        "unknown predicate `within-veiw-of/2`",
        "did you mean `within-view-of`?",
        3,
        5,
    ),
    (
        "wrong_arity",
        "wrong-arity",
        "`parent/3` is not known; `parent` is known with 2 arguments",
        "check the number of arguments of `parent`",
        2,
        36,
    ),
    (
        "unknown_primitive",
        "unknown-primitive",
        "unknown primitive `mvoe/4`",
        "did you mean `move`?",
        2,
        12,
    ),
    (
        "primitive_arity",
        "wrong-arity",
        "primitive `move/3` is not known; `move` is known with 4 arguments",
        "check the number of arguments of `move`",
        2,
        12,
    ),
    (
        "unknown_condition",
        "unknown-condition",
        "unknown condition `within-veiw-of/2`",
        "did you mean `within-view-of`?",
        2,
        12,
    ),
    (
        "unknown_goal",
        "unknown-goal",
        "unknown goal `positoned-at/2`",
        "did you mean `positioned-at`?",
        2,
        17,
    ),
    ("unknown_part", "unknown-part", "unknown body part `nose`", "part nose.", 2, 34),
    (
        "misspelt_part",
        "unknown-part",
        "unknown body part `rigth_hand`",
        "did you mean `right_hand`?",
        2,
        34,
    ),
    (
        "primitive_as_goal",
        "primitive-as-goal",
        "`move/4` is a primitive motion",
        "happen(move(...), [T1, T2])",
        1,
        20,
    ),
    (
        "call_variable",
        "variable-goal",
        "the variable `G` cannot be called as a goal",
        "no call/1",
        1,
        15,
    ),
    (
        "redefine_builtin",
        "redefined-builtin",
        "`true/0` is built in and cannot be redefined",
        "another name",
        1,
        1,
    ),
    ("redefine_holdat", "redefined-builtin", "`holdat/2` is built in", "another name", 1, 1),
    # --- declarations --------------------------------------------------------------------
    (
        "duplicate_rule",
        "duplicate-rule",
        "a rule named `reach_far` is already defined at 2:1",
        "give each rule its own name",
        3,
        6,
    ),
    (
        "unknown_type",
        "unknown-type",
        "unknown parameter type `positon`",
        "did you mean `position`?",
        1,
        22,
    ),
    ("bad_interval", "bad-interval", "an interval is written `[Start, End]`", "`[T1, T2]`", 2, 49),
    (
        "profile_unknown_rule",
        "unknown-target",
        "no rule is named or tagged `reach_fr`",
        "did you mean `reach_far`?",
        3,
        16,
    ),
    (
        "profile_unknown_tag",
        "unknown-target",
        "no rule is named or tagged `bendng`",
        "did you mean `bending`?",
        3,
        21,
    ),
    ("bad_comfort", "bad-comfort", "`comfort` is a number", "comfort = 2", 2, 27),
    (
        "unsupported_directive",
        "unsupported-directive",
        "only the directives `:- dynamic",
        "other directives would run code",
        1,
        4,
    ),
    (
        "effect_not_an_effect",
        "bad-effect",
        "a primitive's body lists its effects",
        "did you mean `initiates positioned-at(...)`?",
        2,
        5,
    ),
    (
        "bad_duration",
        "bad-duration",
        "`duration` is a number of seconds, at least 0",
        "duration = 0.5",
        1,
        54,
    ),
    ("bad_no_option", "bad-option", "the only `no` declaration is `no prelude.`", None, 1, 4),
]


@pytest.mark.parametrize(
    ("name", "code", "message", "hint", "line", "column"), CASES, ids=[c[0] for c in CASES]
)
def test_broken_file(broken_dir, only_error, name, code, message, hint, line, column):
    path = broken_dir / f"{name}.rules"
    diag = only_error(path)
    assert diag.code == code
    assert message in diag.message
    if hint is not None:
        assert diag.hint is not None and hint in diag.hint
    assert (diag.line, diag.column) == (line, column)
    assert diag.path == str(path)
    assert_renders(diag, path)


def test_every_broken_file_has_a_case(broken_dir):
    files = {p.stem for p in broken_dir.glob("*.rules") if not p.stem.startswith("warn_")}
    assert files == {c[0] for c in CASES}
    assert len(CASES) >= 24


@pytest.mark.parametrize(
    "name", ["unterminated_clause", "unknown_predicate", "mismatched_bracket", "bad_comfort"]
)
def test_cli_check_reports_a_broken_file(broken_dir, only_error, capsys, name):
    path = broken_dir / f"{name}.rules"
    diag = only_error(path)
    assert main(["check", str(path)]) == 2
    out, err = capsys.readouterr()
    assert diag.render() in err
    assert f"{path}:{diag.line}:{diag.column}: error:" in err
    assert "1 error(s)" in err
    assert "Traceback" not in out + err
