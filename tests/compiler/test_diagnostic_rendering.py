"""How a diagnostic reaches the terminal (DESIGN.md §4, §11): control characters escaped,
long lines cut to a window round the column, the caret under the place."""

from __future__ import annotations

from posplan.cli.main import main
from posplan.errors import Diagnostic, UsageError, escape_controls

# --- control characters never reach the terminal -------------------------------------------


def test_control_characters_in_a_source_line_are_escaped(tmp_path, capsys):
    # ESC[2J clears the screen, a NUL or a bidi override hides what the line says.
    path = tmp_path / "hostile.rules"
    path.write_bytes(b'p(1).\nq(X) :- "\x1b[2J\xe2\x80\xae" = X, unknown\x00(X).\n')
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\x00" not in err and "\u202e" not in err
    header, line, caret = err.splitlines()[:3]
    assert header.startswith(f"{path}:2:29: error: unexpected character `\\x00`")
    assert line == '    2 | q(X) :- "\\x1b[2J\\u202e" = X, unknown\\x00(X).'
    # The caret stands under the escaped NUL, past the wider escapes before it.
    assert caret.index("^") == line.index("\\x00") and caret.endswith("^~~~")


def test_escapes_in_messages_hints_and_plain_errors():

    d = Diagnostic("error", "x", "bad \x1b[31mred", "f\x07.rules", 1, 3, 1, "ab\rc", "use \x9b")
    text = d.render()
    assert not any(c in text for c in "\x1b\x07\r\x9b")
    assert "f\\x07.rules:1:3: error: bad \\x1b[31mred" in text
    assert text.splitlines()[2].endswith("   ^~~~")  # under the escaped carriage return
    assert UsageError("name\x1b]0;title\x07").render() == "error: name\\x1b]0;title\\x07"
    assert escape_controls("tab\tand\nnewline") == "tab\\x09and\nnewline"


def test_source_lines_break_at_newlines_only():
    from posplan.dsl.source import Source

    source = Source("f.rules", "a.\x0c b.\r\nc.\u2028d.\n")
    assert [source.line(n) for n in (1, 2, 3)] == ["a.\x0c b.", "c.\u2028d.", ""]


def test_a_long_source_line_is_shown_as_a_window_round_the_column():
    line = "p(" + ", ".join(["a"] * 3000) + " ! b)."
    column = line.index("!") + 1
    d = Diagnostic("error", "cut", "the cut", "long.rules", 1, column, 1, line)
    shown, caret = d.render().splitlines()[1:3]
    assert len(shown) < 140 and shown.startswith("    1 | ...") and shown.endswith("! b).")
    assert shown[caret.index("^")] == "!"
    middle = Diagnostic("error", "x", "x", "long.rules", 1, 5000, 1, line)
    shown, caret = middle.render().splitlines()[1:3]
    assert shown.endswith("...") and "..." in shown[:12]
    assert shown[caret.index("^")] == line[4999]
