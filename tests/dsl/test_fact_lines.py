"""The parser's fast path for lines of plain facts (posplan.dsl.fact_lines) gives exactly
what the full grammar gives: the same AST nodes with the same spans, and, for a text with
errors, the same diagnostics at the same places.
"""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from posplan.dsl import fact_lines
from posplan.dsl import parser as parser_module
from posplan.dsl.parser import parse_source
from posplan.dsl.source import Source
from posplan.errors import SourceError


def dump(node: object) -> object:
    """A node as nested tuples, spans included (they take no part in AST equality)."""
    if dataclasses.is_dataclass(node):
        fields = dataclasses.fields(node)
        return (type(node).__name__, *(dump(getattr(node, f.name)) for f in fields))
    if isinstance(node, tuple):
        return tuple(dump(x) for x in node)
    return (type(node).__name__, node)


def outcome(text: str) -> object:
    try:
        return dump(parse_source(Source("t.rules", text)).items)
    except SourceError as e:
        return [d.render() for d in e.diagnostics]


def both(text: str) -> tuple[object, object]:
    """What the parser gives with the fast path, and without it."""
    fast = outcome(text)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(fact_lines, "parse_items", lambda t, full: full(t))
        full = outcome(text)
    return fast, full


ATOMS = st.sampled_from(
    [
        "a",
        "b-c",
        "not",
        "mod",
        "is",
        "rule",
        "'q r'",
        "'it''s'",
        "'a\\nb'",
        "'%#.'",
        "[]",
        "[ ]",
        "'\\q'",
        "'é'",
        "x_1",
    ]
)
NUMBERS = st.sampled_from(
    ["0", "1", "-1", "- 1", "-0.0", "1.5", "2e3", "1.5E-3", "1e999", "9" * 4001, "+1", "007"]
)
LEAVES = st.one_of(ATOMS, NUMBERS, st.sampled_from(["X", "_", "_Y", '"s"', '"a%b"', "Ag.hand"]))


def terms(depth: int) -> st.SearchStrategy[str]:
    if depth == 0:
        return LEAVES
    sub = terms(depth - 1)
    return st.one_of(
        LEAVES,
        st.builds(
            lambda f, a: f"{f}({', '.join(a)})",
            st.sampled_from(["f", "'g h'", "f "]),
            st.lists(sub, min_size=0, max_size=3),
        ),
        st.builds(lambda a: f"[{', '.join(a)}]", st.lists(sub, min_size=1, max_size=3)),
        st.builds(
            lambda a, t: f"[{', '.join(a)} | {t}]", st.lists(sub, min_size=1, max_size=2), sub
        ),
    )


FACT = st.builds(
    lambda lead, name, args, gap, tail: f"{lead}{name}({', '.join(args)}){gap}.{tail}",
    st.sampled_from(["", "", "  ", "\t"]),
    st.sampled_from(["p", "q-r", "'s t'", "rule", "import", "part"]),
    st.lists(terms(2), min_size=1, max_size=4),
    st.sampled_from(["", "", " "]),
    st.sampled_from(["", "", " % note.", "# x", "  ", " p(b).", "\r", ".", "x"]),
)
OTHER = st.sampled_from(
    [
        "",
        "% a comment.",
        "r(X) :- p(X).",
        "r(X) :-",
        "    p(X).",
        "s :- a,",
        "  b(c).",
        "/* p(hidden). */",
        "/*",
        "*/",
        "rule reach: p(X) => q(X).",
        "'open",
        "p(a) = b.",
        ":- dynamic p/1.",
        "q.",
        "x(1) .",
        "bad(,).",
        'ok("still open',
        "f(a)",
        "..",
    ]
)
LINES = st.lists(st.one_of(FACT, FACT, OTHER), min_size=1, max_size=12)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(lines=LINES, newline=st.sampled_from(["\n", "\r\n"]), final=st.booleans())
def test_the_fast_path_gives_what_the_full_grammar_gives(lines, newline, final):
    text = newline.join(lines) + (newline if final else "")
    fast, full = both(text)
    assert fast == full


def test_a_file_of_facts_is_parsed_by_the_fast_path(monkeypatch):
    text = "".join(f"part(p{i}, [a, {i}.5, -{i}], 'x y', \"s\", f(X, _)).\n" for i in range(50))
    text += "rule r: p(X) => q(X).\nlast(1).\n"
    calls: list[str] = []
    full_parse = parser_module._parse_items

    def spy(t: str):
        calls.append(t)
        return full_parse(t)

    monkeypatch.setattr(parser_module, "_parse_items", spy)
    items = parse_source(Source("t.rules", text)).items
    assert len(items) == 52 and [len(c.strip()) for c in calls] == [len("rule r: p(X) => q(X).")]
    monkeypatch.undo()
    fast, full = both(text)
    assert fast == full


@pytest.mark.parametrize(
    "line",
    [
        "p(" + "f(" * 150 + "a" + ")" * 150 + ").",
        "p([" + ", ".join(["1"] * 3000) + "]).",
        "p(" + "[" * 100 + "]" * 100 + ").",
    ],
)
def test_deep_and_long_terms_give_what_the_full_grammar_gives(line):
    fast, full = both(f"a(1).\n{line}\nb(2).\n")
    assert fast == full
