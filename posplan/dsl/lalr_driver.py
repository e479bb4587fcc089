"""A fast driver for the Lark LALR parser of ``grammar.lark``: the same tables, a tighter loop.

Lark's LALR loop spends most of its time outside the grammar: a generator per token, a
:class:`~lark.lexer.Token` built through keyword arguments, an assertion that compares rules,
and a wrapper object per reduction that filters and splices children. This module reads the
tables that Lark built (the parse table, the contextual lexer's per-state scanners, the
``?rule`` and ``-> alias`` shaping of each rule) and runs them in one function, so the
language stays defined by ``grammar.lark`` and Lark, and the result is the same AST.

Only the successful path is fast. At the first token that does not fit, :class:`Fallback` is
raised and the caller parses the text again with Lark itself, so every syntax error carries
Lark's exception and the diagnostic stays exactly what it was.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from re import _compiler as sre_compile  # type: ignore[attr-defined]
from re import _constants as sre  # type: ignore[attr-defined]
from re import _parser as sre_parse  # type: ignore[attr-defined]
from typing import Any

from lark import Lark, Token
from lark.lexer import UnlessCallback
from lark.parsers.lalr_analysis import Shift

_new_str = str.__new__


class Fallback(Exception):
    """The fast path cannot go on (a syntax error, or a grammar feature it does not mirror):
    parse with Lark instead.
    """


class Splice(list):
    """The children of a ``__rule_star_N`` helper rule, spliced into the parent's children
    (Lark builds a tree there and inlines it; a list is cheaper and the same to the parent).
    """

    __slots__ = ()


def _rule_callback(rule: Any, transformer: Any) -> tuple[Callable | None, bool]:
    """The reduction callback for ``rule``, mirroring Lark's ``parse_tree_builder``: anonymous
    tokens (``","``) are dropped, helper rules spliced, single children of ``?rule`` passed up.
    Returns ``(callback, is_unit)``; a unit rule passes its one child up unchanged.
    """
    expansion = rule.expansion
    keep_all = rule.options.keep_all_tokens
    include = [
        (i, not sym.is_term and sym.name.startswith("_"))
        for i, sym in enumerate(expansion)
        if keep_all or not (sym.is_term and sym.filter_out)
    ]
    expand1 = bool(rule.options.expand1 and not rule.alias)
    name = str(rule.alias or rule.options.template_source or rule.origin.name)
    filtering = len(include) < len(expansion) or any(x for _, x in include)
    if expand1 and len(expansion) == 1 and not filtering:
        return None, True
    helper = str(rule.origin.name).startswith("_")
    if helper:
        user: Callable = Splice
    else:
        user = getattr(transformer, name, None)
        if user is None:  # Lark builds a Tree here; so do we, through the same method
            user = functools.partial(transformer.__default__, name, meta=None)
    if not filtering:
        if expand1:
            return (lambda c: c[0] if len(c) == 1 else user(c)), False
        return user, False
    # Generate the filter as straight-line code: it runs once per reduction.
    lines = ["def callback(c):"]
    if include and include[0][1]:
        # As Lark does for left recursion: extend the first spliced list in place (it is
        # never shared), so a list of n items costs O(n), not O(n²).
        lines.append(f"    ch = c[{include[0][0]}]")
        rest = include[1:]
    else:
        lines.append("    ch = []")
        rest = include
    plain = [i for i, x in rest if not x]
    if all(not x for _, x in rest) and lines[-1] == "    ch = []":
        lines[-1] = "    ch = [" + ", ".join(f"c[{i}]" for i in plain) + "]"
    else:
        for i, x in rest:
            lines.append(f"    ch.{'extend' if x else 'append'}(c[{i}])")
    if helper:
        lines.append("    return ch if ch.__class__ is Splice else Splice(ch)")
    elif expand1:
        lines.append("    return ch[0] if len(ch) == 1 else user(ch)")
    else:
        lines.append("    return user(ch)")
    env = {"Splice": Splice, "user": user}
    exec("\n".join(lines), env)  # noqa: S102 - generated from the grammar's rules
    return env["callback"], False


#: Characters for which the lexer picks its regular expression by the first character.
_ASCII = tuple(chr(i) for i in range(128))
_ZERO_WIDTH = {sre.AT, sre.ASSERT, sre.ASSERT_NOT}
_REPEATS = {sre.MAX_REPEAT, sre.MIN_REPEAT, getattr(sre, "POSSESSIVE_REPEAT", sre.MAX_REPEAT)}
_ONE_CHAR = {sre.LITERAL, sre.NOT_LITERAL, sre.ANY, sre.IN}


def _first_chars(regexp: str, flags: int) -> frozenset[str] | None:
    """The ASCII characters a match of ``regexp`` can begin with, or None for "any".

    An over-approximation (a lookahead is treated as matching anything), which is all the
    dispatch needs: a terminal is only left out where it cannot possibly match.
    """
    try:
        parsed = sre_parse.parse(regexp, flags)
    except re.error:
        return None
    state = parsed.state

    def seq(items: Any) -> tuple[set[str] | None, bool]:
        out: set[str] = set()
        for op, av in items:
            chars, nullable = item(op, av)
            if chars is None:
                return None, False
            out |= chars
            if not nullable:
                return out, False
        return out, True

    def item(op: Any, av: Any) -> tuple[set[str] | None, bool]:
        if op in _ONE_CHAR:
            sub = sre_parse.SubPattern(state, [(op, av)])
            test = sre_compile.compile(sub, flags | state.flags).fullmatch
            return {c for c in _ASCII if test(c)}, False
        if op in _ZERO_WIDTH:
            return set(), True
        if op is sre.SUBPATTERN:
            return seq(av[3])
        if op in _REPEATS:
            chars, nullable = seq(av[2])
            return chars, nullable or av[0] == 0
        if op is sre.BRANCH:
            out: set[str] = set()
            nullable = False
            for alt in av[1]:
                chars, n = seq(alt)
                if chars is None:
                    return None, False
                out |= chars
                nullable = nullable or n
            return out, nullable
        return None, False

    chars, _ = seq(parsed)
    return None if chars is None else frozenset(chars)


def _dispatch(scanner: Any, flags: int) -> dict[str, Callable | None]:
    """For each ASCII character, the scanner's regular expression cut down to the terminals
    that can begin with it, in the scanner's order. Python's ``re`` tries the alternatives
    of ``A|B|C`` in turn and takes the first that matches, so leaving out those that cannot
    match changes nothing but the time (about a third of a parse).
    """
    terms = [(t.name, t.pattern.to_regexp()) for t in scanner.terminals]
    firsts = [_first_chars(regexp, flags) for _, regexp in terms]
    compiled: dict[tuple[int, ...], Callable | None] = {(): None}
    out: dict[str, Callable | None] = {}
    for c in _ASCII:
        key = tuple(i for i, f in enumerate(firsts) if f is None or c in f)
        if key not in compiled:
            pattern = "|".join(f"(?P<{terms[i][0]}>{terms[i][1]})" for i in key)
            compiled[key] = re.compile(pattern, flags).match
        out[c] = compiled[key]
    return out


class Tables:
    """What the loop needs, taken from a built :class:`~lark.Lark` LALR parser."""

    def __init__(self, lark: Lark, transformer: Any) -> None:
        frontend = lark.parser
        parser = frontend.parser.parser
        table = parser.parse_table
        if any(isinstance(k, str) for k in parser.callbacks):
            raise Fallback("terminal callbacks")
        self.start = table.start_states["start"]
        self.end = table.end_states["start"]
        self.lexers = self._lexers(frontend.lexer)
        rules: dict[Any, tuple] = {}
        self.actions: dict[int, dict[str, Any]] = {}
        self.gotos: dict[int, dict[str, int]] = {}
        for state, acts in table.states.items():
            actions, gotos = {}, {}
            for sym, (action, arg) in acts.items():
                sym = str(sym)  # Lark's keys are Tokens, whose __eq__ is slow
                if action is Shift:
                    if sym.isupper() or sym == "$END":
                        actions[sym] = arg
                    else:
                        gotos[sym] = arg
                else:
                    if arg not in rules:
                        callback, unit = _rule_callback(arg, transformer)
                        rules[arg] = (len(arg.expansion), callback, str(arg.origin.name), unit)
                    actions[sym] = rules[arg]
            self.actions[state] = actions
            self.gotos[state] = gotos
        self.dropped = self._dropped_terminals(rules)
        self.unit_end: dict[tuple[int, str, str], int] = {}

    @staticmethod
    def _dropped_terminals(rules: dict[Any, tuple]) -> frozenset[str]:
        """Terminals that every rule filters out of its children (anonymous punctuation)."""
        seen, kept = set(), set()
        for rule in rules:
            for sym in rule.expansion:
                if sym.is_term:
                    seen.add(str(sym.name))
                    if rule.options.keep_all_tokens or not sym.filter_out:
                        kept.add(str(sym.name))
        return frozenset(seen - kept)

    def follow_units(self, below: int, origin: str, ttype: str) -> int:
        """The state a chain of unit reductions ends in: reduce to ``origin`` over the state
        ``below``, and again while the lookahead ``ttype`` asks for a unit reduction.
        """
        state = self.gotos[below][origin]
        while True:
            act = self.actions[state].get(ttype)
            if act is None or act.__class__ is int or not act[3]:
                return state
            state = self.gotos[below][act[2]]

    @staticmethod
    def _lexers(contextual: Any) -> dict[int, tuple]:
        """Per parser state: the scanner's match, ignored and multi-line token types, and
        for each word-like terminal the keywords it turns into (Lark's ``UnlessCallback``).
        """
        out: dict[int, tuple] = {}
        shared: dict[int, tuple] = {}
        for state, lexer in contextual.lexers.items():
            info = shared.get(id(lexer))
            if info is None:
                scanner = lexer.scanner
                if len(scanner._mres) != 1:
                    raise Fallback("split scanner")
                keywords = {}
                for name, callback in lexer.callback.items():
                    if not isinstance(callback, UnlessCallback):
                        raise Fallback(f"lexer callback for {name}")
                    words: dict[str, str] = {}
                    for term in callback.scanner.terminals:
                        if term.pattern.type != "str" or term.pattern.flags:
                            raise Fallback(f"keyword {term.name}")
                        words.setdefault(term.pattern.value, term.name)
                    keywords[name] = words
                dispatch = _dispatch(scanner, lexer.g_regex_flags)
                info = (
                    scanner._mres[0].match,
                    dispatch,
                    lexer.ignore_types,
                    lexer.newline_types,
                    keywords,
                )
                shared[id(lexer)] = info
            out[state] = info
        return out


def parse(tables: Tables, text: str) -> Any:
    """Run the LALR automaton over ``text``; the value the ``start`` rule's callback made.

    Mirrors Lark's ``ContextualLexer`` + ``ParserState.feed_token``: the lexer of the state
    on top of the stack scans the next token; reductions run until that token is shifted.
    Two shortcuts keep the result the same: a token that every rule drops (``","``, ``")"``)
    goes on the stack as its bare text, and a chain of unit reductions (``VAR`` is a
    ``primary`` is a ``unary`` ... is an ``expr``) jumps to the state the chain ends in.
    """
    start, end, lexers, actions, gotos = (
        tables.start,
        tables.end,
        tables.lexers,
        tables.actions,
        tables.gotos,
    )
    dropped, unit_end = tables.dropped, tables.unit_end
    states = [start]
    values: list = []
    pos, line, line_start, n = 0, 1, 0, len(text)
    state = start
    while True:
        tok = None
        ttype = "$END"
        while pos < n:
            full, dispatch, ignore, newline, keywords = lexers[state]
            match = dispatch.get(text[pos], full)
            m = None if match is None else match(text, pos)
            if m is None:
                raise Fallback("unexpected character")
            value = m.group(0)
            kind = m.lastgroup
            first, tline, column = pos, line, pos - line_start + 1
            pos += len(value)
            if kind in newline:
                count = value.count("\n")
                if count:
                    line += count
                    line_start = first + value.rindex("\n") + 1
            if kind in ignore:
                continue
            words = keywords.get(kind)
            if words is not None:
                kind = words.get(value, kind)
            ttype = kind
            if kind in dropped:
                tok = value
                break
            tok = _new_str(Token, value)
            tok.type = kind
            tok.value = value
            tok.start_pos = first
            tok.line = tline
            tok.column = column
            tok.end_line = line
            tok.end_column = pos - line_start + 1
            tok.end_pos = pos
            break
        acts = actions[state]
        while True:
            act = acts.get(ttype)
            if act is None:
                raise Fallback("unexpected token")
            if act.__class__ is int:
                if tok is None:
                    raise Fallback("end of input")
                states.append(act)
                values.append(tok)
                state = act
                break
            size, callback, origin, unit = act
            if unit and tok is not None:
                below = states[-2]
                key = (below, origin, ttype)
                state = unit_end.get(key)
                if state is None:
                    state = unit_end[key] = tables.follow_units(below, origin, ttype)
                states[-1] = state
                acts = actions[state]
                continue
            if unit:
                del states[-1]
                value = values[-1]
            else:
                if size:
                    children = values[-size:]
                    del states[-size:]
                    del values[-size:]
                else:
                    children = []
                value = callback(children)
                values.append(value)
            state = gotos[states[-1]][origin]
            states.append(state)
            if tok is None and state == end:
                return value
            acts = actions[state]
