"""Turning Lark's syntax exceptions into diagnostics a rule writer can act on.

Lark reports the unexpected token and the set of terminals it would have accepted; this
module names them as the rule writer sees them (`` `.` `` rather than ``END``), recognises the
common mistakes (a clause without its full stop, Prolog's cut, an unclosed quote) and
suggests the fix.
"""

from __future__ import annotations

from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from posplan.dsl.ast import Span
from posplan.dsl.source import Source
from posplan.errors import Diagnostic

_TERMINAL_NAMES = {
    "END": "`.` (the end of the clause)",
    "COMMA": "`,`",
    "RPAR": "`)`",
    "LPAR": "`(`",
    "RSQB": "`]`",
    "LSQB": "`[`",
    "BAR": "`|`",
    "COLON": "`:`",
    "NECK": "`:-`",
    "IMPLIES": "`=>`",
    "QMARK": "`?`",
    "NAF": "`\\+`",
    "NOT": "`not`",
    "IS": "`is`",
    "IF": "`if`",
    "AND": "`and`",
    "EQUALS": "`=`",
    "COMPARE": "a comparison",
    "PLUS": "`+`",
    "MINUS": "`-`",
    "SLASH": "`/`",
    "MULOP": "an operator",
    "POWOP": "`**`",
    "PATHDOT": "`.` before a part name",
    "VAR": "a variable",
    "ATOM": "a name",
    "QATOM": "a quoted name",
    "FUNCTOR": "a compound term",
    "INT": "a number",
    "FLOAT": "a number",
    "STRING": "a string",
    "$END": "the end of the file",
}

# Terms can begin with any of these; listing them one by one would only be noise.
_TERM_START = {"VAR", "ATOM", "QATOM", "FUNCTOR", "INT", "FLOAT", "STRING", "LSQB", "LPAR"}

_UNSUPPORTED = {
    "!": (
        "the cut `!` is not part of the pure Horn subset posplan accepts",
        "write the alternatives as separate clauses, with conditions that exclude each other",
    ),
    ";": (
        "disjunction `;` is not part of the pure Horn subset posplan accepts",
        "write each alternative as its own clause with the same head",
    ),
    "{": ("braces `{...}` are not part of the rule language", None),
    "}": ("braces `{...}` are not part of the rule language", None),
}


def _expected(names: set[str]) -> str:
    shown: list[str] = []
    if names & _TERM_START:
        shown.append("a term")
    for name in sorted(names - _TERM_START):
        label = _TERMINAL_NAMES.get(name)
        if label and label not in shown:
            shown.append(label)
    if not shown:
        return ""
    if len(shown) == 1:
        return shown[0]
    return ", ".join(shown[:-1]) + " or " + shown[-1]


def _previous_token_end(text: str, pos: int) -> tuple[int, int] | None:
    """Line and column just after the last non-blank character before ``pos``, skipping
    comments; None when there is none.
    """
    i = pos - 1
    while i >= 0:
        line_start = text.rfind("\n", 0, i + 1) + 1
        line = text[line_start : i + 1]
        cut = _strip_comment(line)
        stripped = cut.rstrip()
        if stripped:
            line_no = text.count("\n", 0, line_start) + 1
            return line_no, len(stripped) + 1
        i = line_start - 2
    return None


def _strip_comment(line: str) -> str:
    quote = None
    for k, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch in "%#":
            return line[:k]
    return line


def describe_syntax_error(source: Source, exc: UnexpectedInput | UnexpectedEOF) -> Diagnostic:
    """One diagnostic for a Lark syntax exception raised while parsing ``source``."""
    text = source.text
    if isinstance(exc, UnexpectedCharacters):
        return _bad_character(source, exc)
    if isinstance(exc, UnexpectedToken) and exc.token.type != "$END":
        return _bad_token(source, exc)
    # End of input in the middle of a clause.
    where = _previous_token_end(text, len(text)) or (1, 1)
    span = Span(where[0], where[1], where[0], where[1] + 1)
    return source.diagnostic(
        "error",
        "unterminated-clause",
        "unexpected end of file: the last clause is not finished",
        span,
        hint="end every clause with `.` followed by a space or a new line",
    )


def _bad_character(source: Source, exc: UnexpectedCharacters) -> Diagnostic:
    text = source.text
    pos = exc.pos_in_stream
    char = text[pos] if pos < len(text) else ""
    span = Span(exc.line, exc.column, exc.line, exc.column + 1)
    if char in _UNSUPPORTED:
        message, hint = _UNSUPPORTED[char]
        return source.diagnostic("error", "unsupported", message, span, hint=hint)
    if text.startswith("->", pos):
        return source.diagnostic(
            "error",
            "unsupported",
            "if-then-else `->` is not part of the pure Horn subset posplan accepts",
            span,
            hint="write each case as its own clause",
        )
    if char in "'\"":
        kind = "quoted name" if char == "'" else "string"
        return source.diagnostic(
            "error",
            "unterminated-quote",
            f"this {kind} is not closed on its line",
            span,
            hint=f"add the closing {char}",
        )
    if char == "." and pos + 1 < len(text) and text[pos + 1].isdigit():
        return source.diagnostic(
            "error",
            "bad-path",
            "a part name must begin with a letter: write `Ag.Hand` or `agent.right_hand`",
            span,
        )
    expected = _expected(set(exc.allowed or ()))
    message = f"unexpected character `{char}`" if char.strip() else "unexpected character"
    if expected:
        message += f"; expected {expected}"
    return source.diagnostic("error", "syntax", message, span)


def _bad_token(source: Source, exc: UnexpectedToken) -> Diagnostic:
    tok = exc.token
    expected_names = set(exc.accepts or exc.expected or ())
    span = Span(tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + 1)
    # A clause that runs into the next one: the full stop was forgotten.
    if "END" in expected_names:
        prev = _previous_token_end(source.text, tok.start_pos)
        if prev is not None and prev[0] < tok.line:
            where = Span(prev[0], prev[1], prev[0], prev[1] + 1)
            return source.diagnostic(
                "error",
                "unterminated-clause",
                "this clause is not terminated: expected `.` at its end",
                where,
                hint="add `.` here; the next clause begins on line " + str(tok.line),
            )
    if tok.type == "PATHDOT" or (tok.type == "END" and "PATHDOT" in expected_names):
        return source.diagnostic(
            "error",
            "bad-path",
            "a part path is an agent and one part: `Ag.Hand` or `agent.right_hand`",
            span,
        )
    if tok.type == "END" and str(tok) == "." and expected_names & {"RPAR", "RSQB", "COMMA"}:
        return source.diagnostic(
            "error",
            "unterminated-clause",
            "the clause ends before its brackets are closed",
            span,
            hint="close every `(` and `[` before the final `.`",
        )
    shown = f"`{tok}`" if str(tok) else _TERMINAL_NAMES.get(tok.type, tok.type)
    message = f"unexpected {shown}"
    expected = _expected(expected_names)
    if expected:
        message += f"; expected {expected}"
    hint = None
    if tok.type == "IMPLIES" and "NECK" in expected_names:
        hint = "a rule has one head: `body => head` or `head :- body`"
    elif tok.type == "LPAR":
        hint = "a functor must touch its `(`: write `f(X)`, not `f (X)`"
    return source.diagnostic("error", "syntax", message, span, hint=hint)
