"""Parsing ``.rules`` text into the AST (paper §2.3): the first stage of the pipeline.

The grammar (``grammar.lark``, package data) is loaded once into an LALR parser whose
transformer builds AST nodes while it parses. The parser's tables are run by
:mod:`posplan.dsl.lalr_driver`, a tighter loop than Lark's own; at a syntax error the text is
parsed again by Lark, so that errors are Lark's. Lark's exceptions never leave this module:
each becomes a :class:`~posplan.errors.SourceError` with ``file:line:col``, the line, a caret,
what was expected, and a likely fix.
"""

from __future__ import annotations

import functools
import gc
import re
from contextlib import contextmanager
from dataclasses import replace
from importlib import resources
from pathlib import Path

from lark import Lark
from lark.exceptions import UnexpectedEOF, UnexpectedInput

from posplan.dsl import ast, fact_lines
from posplan.dsl.source import Source
from posplan.dsl.syntax_errors import describe_syntax_error
from posplan.dsl.transform import ShapeError, ToAst
from posplan.errors import Diagnostic, SourceError
from posplan.input_files import read_text

try:  # the fast driver reads CPython's regular-expression internals; without them, Lark alone
    from posplan.dsl import lalr_driver
except ImportError:  # pragma: no cover - only on a Python whose `re` internals moved
    lalr_driver = None  # type: ignore[assignment]

_COMMENT_TYPES = frozenset({"COMMENT", "BLOCK_COMMENT"})


@functools.cache
def _parser() -> Lark:
    grammar = resources.files("posplan.dsl").joinpath("grammar.lark").read_text("utf-8")
    return Lark(
        grammar,
        parser="lalr",
        lexer="contextual",
        transformer=ToAst(),
        maybe_placeholders=False,
    )


@functools.cache
def _tables() -> lalr_driver.Tables | None:
    if lalr_driver is None:
        return None
    parser = _parser()
    try:
        return lalr_driver.Tables(parser, parser.options.transformer)
    except lalr_driver.Fallback:  # a grammar feature the driver does not mirror: use Lark
        return None


@contextmanager
def gc_paused():
    """Pause the cyclic garbage collector. Parsing and compiling make millions of small
    acyclic objects; the collector, triggered again and again by the allocations, would scan
    the growing AST for nothing (a third of the time of compiling a large file).
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _parse_items(text: str) -> tuple[ast.Item, ...]:
    """The items of ``text``: by the fast driver, or by Lark when it stops (at an error)."""
    tables = _tables()
    with gc_paused():
        if tables is not None:
            try:
                return lalr_driver.parse(tables, text)
            except lalr_driver.Fallback:
                pass
        return _parser().parse(text)


#: How many syntax errors one file reports before the parser gives up on it.
MAX_SYNTAX_ERRORS = 20
_CLAUSE_END = re.compile(r"\.(?=[\s%#]|/\*|\Z)")
_SYNTAX_ERRORS = (ShapeError, UnexpectedInput, UnexpectedEOF)


def _diagnose(source: Source, exc: Exception) -> Diagnostic:
    if isinstance(exc, ShapeError):
        return source.diagnostic("error", exc.code, exc.message, exc.span, hint=exc.hint)
    return describe_syntax_error(source, exc)


def _offset(text: str, line: int, column: int) -> int:
    start = 0
    for _ in range(line - 1):
        start = text.index("\n", start) + 1
    return start + column - 1


def parse_source(source: Source) -> ast.RuleFile:
    """Parse one source text into a :class:`~posplan.dsl.ast.RuleFile`.

    On a syntax error it does what Prolog systems do: note the error, skip to the end of
    that clause (the next full stop), and read on, so that one run reports every clause in
    error (up to :data:`MAX_SYNTAX_ERRORS`); then raises :class:`SourceError` with them all.
    The skipped text is blanked, not cut, so every later position stays exact.
    """
    try:
        with gc_paused():
            return ast.RuleFile(source.path, fact_lines.parse_items(source.text, _parse_items))
    except _SYNTAX_ERRORS as exc:
        diagnostics = [_diagnose(source, exc)]
    text = source.text
    while len(diagnostics) < MAX_SYNTAX_ERRORS:
        last = diagnostics[-1]
        try:
            at = _offset(text, last.line, last.column)
        except ValueError:  # the error is at the very end
            break
        end = _CLAUSE_END.search(text, at)
        if end is None:
            break
        text = re.sub(r"[^\n]", " ", text[: end.end()]) + text[end.end() :]
        try:
            _parse_items(text)
            break
        except _SYNTAX_ERRORS as exc:
            found = _diagnose(Source(source.path, text), exc)
            # Show the line as the writer wrote it, not with the skipped part blanked.
            diagnostics.append(replace(found, source_line=source.line(found.line)))
    raise SourceError(diagnostics)


def parse_source_with_comments(
    source: Source,
) -> tuple[ast.RuleFile, list[tuple[int, int, str]]]:
    """Parse ``source`` and also return its comments as ``(line, column, text)``, for the
    formatter. The comments come from a second pass of Lark's lexer that keeps what the
    parser ignores; the text has parsed, so that pass cannot fail.
    """
    tree = parse_source(source)
    comments = [
        (tok.line, tok.column, str(tok).rstrip())
        for tok in _parser().lex(source.text, dont_ignore=True)
        if tok.type in _COMMENT_TYPES
    ]
    return tree, comments


def parse_text(text: str, path: str = "<text>") -> ast.RuleFile:
    """Parse ``text`` as a ``.rules`` file named ``path`` (the name appears in messages)."""
    return parse_source(Source(path, text))


def read_source(path: str | Path) -> Source:
    """Read a ``.rules`` file as UTF-8 within the rule-file size cap; a device, a folder, a
    missing or unreadable file is a :class:`UsageError` (:mod:`posplan.input_files`).
    """
    return Source(str(path), read_text(path, "rules"))


def parse_file(path: str | Path) -> ast.RuleFile:
    """Read and parse one ``.rules`` file."""
    return parse_source(read_source(path))


def parse_goal(text: str, path: str = "<goal>") -> ast.Term:
    """Parse a goal such as ``pick-up(agent, block)`` (a task file's ``goal``, or the goal of
    ``posplan query``): one term, with or without a final full stop.
    """
    stripped = text.rstrip()
    if not stripped.endswith("."):
        stripped += "."
    source = Source(path, stripped)
    rule_file = parse_source(source)
    if len(rule_file.items) != 1 or not isinstance(rule_file.items[0], ast.Clause):
        raise SourceError(
            [
                source.diagnostic(
                    "error",
                    "bad-goal",
                    "a goal is one term such as `pick-up(agent, block)`",
                    ast.Span(1, 1, 1, len(text) + 1),
                )
            ]
        )
    clause = rule_file.items[0]
    if clause.style != "fact":
        raise SourceError(
            [
                source.diagnostic(
                    "error",
                    "bad-goal",
                    "a goal is one term, not a rule",
                    clause.span,
                    hint="write only the goal, e.g. `ancestor(tom, X)`",
                )
            ]
        )
    return clause.head
