"""Turning Lark's syntax exceptions into diagnostics a rule writer can act on.

Lark reports the unexpected token and the set of terminals it would have accepted; this
module names them as the rule writer sees them (`` `.` `` rather than ``END``), recognises the
common mistakes (a clause without its full stop, an unclosed bracket or comment, Prolog's cut
and if-then-else, an unclosed quote) and suggests the fix, in the manner of Lark's own
``match_examples`` but keyed on the tokens around the error. The names of the terminals are
in :mod:`posplan.dsl.expected_tokens`, the scanning of the raw text around an error in
:mod:`posplan.dsl.source_scan`.
"""

from __future__ import annotations

import re

from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from posplan.dsl.ast import Span
from posplan.dsl.expected_tokens import TERM_START, TERMINAL_NAMES, expected_text
from posplan.dsl.source import Source
from posplan.dsl.source_scan import line_col, open_brackets, previous_token_end, span_at
from posplan.errors import Diagnostic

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
_IF_THEN_ELSE = (
    "if-then-else `->` is not part of the pure Horn subset posplan accepts",
    "write each case as its own clause",
)

# How each declaration reads, for a mistake made right after its keyword.
_DECLARATION_USAGE = {
    "import": '`import reach.` or `import "my/rules.rules".`',
    "part": "`part left_hand [pivot = left_shoulder].`",
    "relation": "`relation near(Position: position, Part: part).`",
    "constraint": "`constraint balanced(Agent: agent).`",
    "function": "`function distance(A: position, B: position).`",
    "primitive": "`primitive grasp(Ag: agent, Hand: part) [duration = 0.5]: initiates ...`",
    "deduction": "`deduction name: conditions => condition.`",
    "profile": "`profile weak-waist: bending + 5.`",
    "task": "`task name(Params): literals.`",
    "rule": "`rule name [comfort = 1]: conditions => head.`",
}

_CLOSER = {"(": ")", "[": "]"}


def _open_comment(source: Source, start: int) -> Diagnostic:
    return source.diagnostic(
        "error",
        "unterminated-comment",
        "this `/*` comment is never closed",
        span_at(source.text, start, 2),
        hint="end the comment with `*/`",
    )


def describe_syntax_error(source: Source, exc: UnexpectedInput | UnexpectedEOF) -> Diagnostic:
    """One diagnostic for a Lark syntax exception raised while parsing ``source``."""
    text = source.text
    pos = getattr(exc, "pos_in_stream", None)
    if isinstance(exc, UnexpectedToken):
        pos = exc.token.start_pos if exc.token.type != "$END" else len(text)
    stack, comment = open_brackets(text, len(text) if pos is None else pos)
    if comment is None and pos is not None:
        # The error may be the `/` of the unclosed `/*` itself, or the `*` after it.
        for start in (pos, pos - 1):
            if start >= 0 and text.startswith("/*", start) and "*/" not in text[start + 2 :]:
                comment = start
                break
    if comment is not None:
        return _open_comment(source, comment)
    if isinstance(exc, UnexpectedCharacters):
        return _bad_character(source, exc)
    if isinstance(exc, UnexpectedToken) and exc.token.type != "$END":
        return _bad_token(source, exc, stack)
    # End of input in the middle of a clause.
    if stack:
        bracket, at = stack[-1]
        return source.diagnostic(
            "error",
            "unclosed-bracket",
            f"this `{bracket}` is never closed: the file ends first",
            span_at(text, at),
            hint=f"close it with `{_CLOSER[bracket]}`, then end the clause with `.`",
        )
    where = previous_token_end(text, len(text)) or (1, 1)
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
            "error", "unsupported", *_IF_THEN_ELSE[:1], span, hint=_IF_THEN_ELSE[1]
        )
    if char in "'\"":
        kind = "quoted name" if char == "'" else "string"
        return source.diagnostic(
            "error",
            "unterminated-quote",
            f"this {kind} is not closed on its line",
            span,
            hint=f"add the closing {char} (a {kind} cannot run over a line break)",
        )
    if char == "." and pos + 1 < len(text) and text[pos + 1].isdigit():
        digits = re.match(r"\d+", text[pos + 1 :])
        width = len(digits.group(0)) if digits else 1
        return source.diagnostic(
            "error",
            "bad-path",
            "a part name must begin with a letter: write `Ag.Hand` or `agent.right_hand`",
            Span(exc.line, exc.column + 1, exc.line, exc.column + 1 + width),
            hint="parts are declared with names, e.g. `part right_hand.`",
        )
    expected = expected_text(set(exc.allowed or ()))
    message = f"unexpected character `{char}`" if char.strip() else "unexpected character"
    if expected:
        message += f"; expected {expected}"
    return source.diagnostic("error", "syntax", message, span)


def _bad_token(source: Source, exc: UnexpectedToken, stack: list[tuple[str, int]]) -> Diagnostic:
    text = source.text
    tok = exc.token
    expected_names = set(exc.accepts or exc.expected or ())
    span = Span(tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + 1)
    before = text[: tok.start_pos]
    # `->` lexes as `-` then `>`; only the second is refused.
    if tok.type == "COMPARE" and str(tok).startswith(">") and before.endswith("-"):
        where = Span(tok.line, tok.column - 1, tok.line, tok.column + 1)
        return source.diagnostic(
            "error", "unsupported", _IF_THEN_ELSE[0], where, hint=_IF_THEN_ELSE[1]
        )
    if tok.type in ("RPAR", "RSQB"):
        closer = str(tok)
        if not stack:
            return source.diagnostic(
                "error",
                "unmatched-bracket",
                f"this `{closer}` closes nothing: there is no open bracket before it",
                span,
                hint="remove it, or add the missing opening bracket",
            )
        bracket, at = stack[-1]
        if _CLOSER[bracket] != closer:
            line, col = line_col(text, at)
            return source.diagnostic(
                "error",
                "unclosed-bracket",
                f"this `{closer}` comes before the `{bracket}` opened at {line}:{col} is closed",
                span,
                hint=f"close the `{bracket}` with `{_CLOSER[bracket]}` first",
            )
    # A clause that runs into the next one: the full stop was forgotten.
    if "END" in expected_names:
        prev = previous_token_end(text, tok.start_pos)
        if prev is not None and prev[0] < tok.line:
            where = Span(prev[0], prev[1], prev[0], prev[1] + 1)
            return source.diagnostic(
                "error",
                "unterminated-clause",
                "this clause is not terminated: expected `.` at its end",
                where,
                hint="add `.` here; the next clause begins on line " + str(tok.line),
            )
    if tok.type == "END" and stack:
        # Point at the bracket left open: the full stop is where the parser noticed, but
        # the fix belongs to the bracket (or to a `.` typed for a `,`, named in the message).
        bracket, at = stack[-1]
        return source.diagnostic(
            "error",
            "unclosed-bracket",
            f"this `{bracket}` is not closed: the clause ends first, at {tok.line}:{tok.column}",
            span_at(text, at),
            hint=f"close it with `{_CLOSER[bracket]}` before the final `.`",
        )
    if tok.type == "PATHDOT" and before[-1:] in (")", "]", "'", '"'):
        return source.diagnostic(
            "error",
            "full-stop",
            "a full stop that ends a clause must be followed by a space or a new line",
            span,
            hint="`.` directly before a name joins an agent and its part (`Ag.Hand`)",
        )
    if tok.type == "PATHDOT" or (tok.type == "END" and "PATHDOT" in expected_names):
        return source.diagnostic(
            "error",
            "bad-path",
            "a part path is an agent and one part: `Ag.Hand` or `agent.right_hand`",
            span,
            hint="a part of a part cannot be named; declare the part itself with `part`",
        )
    shown = f"`{tok}`" if str(tok) else TERMINAL_NAMES.get(tok.type, tok.type)
    message = f"unexpected {shown}"
    expected = expected_text(expected_names)
    if expected:
        message += f"; expected {expected}"
    return source.diagnostic(
        "error", "syntax", message, span, hint=_hint(text, tok, expected_names)
    )


def _hint(text: str, tok, expected_names: set[str]) -> str | None:
    """A likely fix for an unexpected token, judged from the text just before it."""
    before = text[: tok.start_pos]
    line_start = before.rfind("\n") + 1
    clause_so_far = before[line_start:]
    if tok.type == "IMPLIES" and "NECK" in expected_names:
        return "a rule has one head: `body => head` or `head :- body`"
    if tok.type == "IMPLIES" and ":-" in clause_so_far:
        return "a clause is written either `head :- body` or `body => head`, not both"
    if tok.type == "LPAR":
        if re.search(r"[A-Za-z0-9_]\.[A-Za-z_][A-Za-z0-9_-]*$", before):
            return "`.` before a name makes a part path; end a clause with `.` and a space"
        if before[-1:].isspace():
            return "a functor must touch its `(`: write `f(X)`, not `f (X)`"
        return None
    if tok.type == "END" and expected_names == {"SLASH"}:
        return "name each predicate with its arity, e.g. `p/1`"
    first = re.match(r"\s*([a-z][A-Za-z0-9_-]*)\s+$", clause_so_far)
    if first and first.group(1) in _DECLARATION_USAGE:
        word = first.group(1)
        article = "an" if word[0] in "aeiou" else "a"
        return f"{article} `{word}` declaration reads " + _DECLARATION_USAGE[word]
    if expected_names & {"COMMA", "END"} and tok.type in TERM_START | {"QMARK", "NAF"}:
        return f"a `,` (or the `.` that ends the clause) may be missing before `{tok}`"
    return None
