"""Property tests of the parser, the compiler and the formatter (STYLE.md habit 11).

(a) Token soup and (b) mutated good files either parse (and compile) or give posplan
diagnostics, never another exception; whatever parses also formats, and the formatted text
parses to the same tree. (c) Random syntax trees print, read back to themselves, and format
idempotently; random sloppy layouts of them (odd spacing, extra brackets, comments) format to
text that parses to the same tree.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from helpers.sloppy_writer import BINARY, COMPARE, Sloppy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from posplan.compiler import check_rules
from posplan.dsl import ast
from posplan.dsl.formatter import format_source, item
from posplan.dsl.parser import parse_text
from posplan.dsl.source import Source
from posplan.errors import SourceError

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "examples" / "paper_rules" / "paper.rules").read_text("utf-8")
PRELUDE = (ROOT / "posplan" / "stdlib_rules" / "prelude.rules").read_text("utf-8")
PROLOG = """\
% Naive reverse and six queens, in the Prolog subset.
:- dynamic seen/1.

app([], L, L).
app([H | T], L, [H | R]) :- app(T, L, R).
nrev([], []).
nrev([H | T], R) :- nrev(T, RT), app(RT, [H], R).

queens(N, Qs) :- range(1, N, Ns), perm(Ns, Qs), safe(Qs).
range(N, N, [N]).
range(I, N, [I | T]) :- I < N, J is I + 1, range(J, N, T).
sel(X, [X | T], T).
sel(X, [H | T], [H | R]) :- sel(X, T, R).
perm([], []).
perm(L, [H | T]) :- sel(H, L, R), perm(R, T).
safe([]).
safe([Q | Qs]) :- no_attack(Q, Qs, 1), safe(Qs).
no_attack(_, [], _).
no_attack(Q, [Q1 | Qs], D) :-
    Q =\\= Q1 + D, Q =\\= Q1 - D, \\+ Q == 'q a', D1 is D + 1,
    no_attack(Q, Qs, D1).  /* recursion */
"""
GOOD = {"paper.rules": PAPER, "prelude.rules": PRELUDE, "prolog.rules": PROLOG}

# Few examples each, no example database, the same examples on every run: fast and steady.
FEW = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@pytest.fixture(autouse=True, scope="module")
def _no_cache():
    # The autouse fixture in conftest does this per test; hypothesis wants it module-wide.
    old = os.environ.get("POSPLAN_NO_CACHE")
    os.environ["POSPLAN_NO_CACHE"] = "1"
    yield
    if old is None:
        del os.environ["POSPLAN_NO_CACHE"]


def fmt(text: str) -> str:
    return format_source(Source("t.rules", text))


def assert_diagnostics(diagnostics, path: str) -> None:
    assert diagnostics, "an error without a diagnostic"
    for d in diagnostics:
        assert d.path == path and d.line >= 1 and d.column >= 1, d
        assert d.render().startswith(f"{path}:{d.line}:{d.column}: {d.severity}: ")


def assert_total(text: str) -> None:
    """Parse, compile and, if it parsed, format ``text``: only posplan errors may result."""
    try:
        tree = parse_text(text, "t.rules")
    except SourceError as exc:
        assert_diagnostics(exc.diagnostics, "t.rules")
        tree = None
    result = check_rules(texts=[("t.rules", text)], use_cache=False)
    if result.program is None:
        assert result.errors
    for d in result.diagnostics:
        assert d.render()
    if tree is not None:
        out = fmt(text)
        assert parse_text(out, "t.rules").items == tree.items
        assert fmt(out) == out


# --- (a) token soup ----------------------------------------------------------------------

WORDS = """rule import no prelude part relation constraint function primitive deduction profile
task initiates terminates duration if and not is mod rem holdat achieve happen move reach
within-view-of dynamic X Y _ T1 T2 Ag Hand Ag.Hand agent.eyes a.b 'q a' 'open "s" "open
1 -1 2.5 1e3 1e999 ( ) [ ] | , . :- => ⇒ ? ?not \\+ = \\= == =< >= =:= =\\= @< + - * / //
** ^ : # % /* */ p(a) f(X,Y) [T1,T2] [a|T] [k=1]""".split()
SEPARATORS = ["", " ", "\n", ". ", ".\n", "% c\n", "/* c */"]
token_soup = st.lists(
    st.one_of(st.sampled_from(WORDS), st.sampled_from(SEPARATORS), st.characters()),
    max_size=40,
).map("".join)


@FEW
@given(token_soup)
def test_token_soup_gives_diagnostics_or_a_program(text: str) -> None:
    assert_total(text)


def test_token_soup_examples_reach_both_outcomes() -> None:
    # The soup is not all noise: some of it parses, and an error points at its place.
    assert_total("p(a). rule r: holdat(f, T1) => achieve(Ag, g, [T1, T2]).")
    with pytest.raises(SourceError) as info:
        parse_text("p(a) :- .", "t.rules")
    assert info.value.diagnostics[0].line == 1
    assert info.value.diagnostics[0].column == 9


# --- (b) mutations of good files ---------------------------------------------------------

_TOKEN = re.compile(r"[A-Za-z_][\w-]*|\d+(?:\.\d+)?|\s+|.", re.S)
INSERTS = list("().,[]|:-?'\"%#/*\\ \n=") + ["=>", ":-", "?not ", "\\+ ", "rule ", "/*", "p("]


@st.composite
def mutated(draw) -> str:
    text = draw(st.sampled_from(sorted(GOOD.values())))
    for _ in range(draw(st.integers(1, 3))):
        tokens = draw(st.booleans())
        units = _TOKEN.findall(text) if tokens else list(text)
        i = draw(st.integers(0, len(units) - 1))
        op = draw(st.sampled_from(["delete", "insert", "swap", "duplicate"]))
        if op == "delete":
            del units[i]
        elif op == "insert":
            units.insert(i, draw(st.sampled_from(INSERTS + units[:: max(1, len(units) // 20)])))
        elif op == "swap" and i + 1 < len(units):
            units[i], units[i + 1] = units[i + 1], units[i]
        else:
            units.insert(i, units[i])
        text = "".join(units)
    return text


@FEW
@given(mutated())
def test_mutated_files_give_diagnostics_or_a_program(text: str) -> None:
    assert_total(text)


@pytest.mark.parametrize("name", sorted(GOOD))
def test_good_files_compile_and_format(name: str) -> None:
    result = check_rules(texts=[(name, GOOD[name])], use_cache=False)
    assert result.program is not None and not result.errors
    assert_total(GOOD[name])


# --- (c) random syntax trees -------------------------------------------------------------

KEYWORDS = ["not", "is", "mod", "rem", "if", "and", "rule", "import", "no", "part", "dynamic"]
PLAIN = ["a", "foo", "within-view-of", "b2", "x_Y", "a-b-c", *KEYWORDS]
QUOTED = [
    "hello world",
    "[]",
    "it's",
    "A",
    "_x",
    "",
    "back\\slash",
    "new\nline",
    "tab\t",
    "cr\r",
    "%",
    "#",
    ".",
    "-",
    "+",
    ",",
    "=",
    "é",
    "1",
    "a-B",
    "a-",
    "a--b",
]
VARS = ["X", "Y", "T1", "_", "_G", "Ag", "Hand"]

names = st.sampled_from(PLAIN + QUOTED) | st.text(max_size=4)
plain = st.sampled_from(PLAIN)
variables = st.sampled_from(VARS).map(ast.Var)
numbers = st.one_of(
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0, -1, 1.5, -0.5, 1e-7, 1e16, 2.0, 10**400]),
).map(ast.Number)
leaves = st.one_of(
    variables,
    names.map(ast.Atom),
    numbers,
    st.text(max_size=6).map(ast.String),
    st.builds(ast.PartPath, variables | plain.map(ast.Atom), variables | plain.map(ast.Atom)),
)


def _compound(children):
    args = children | st.builds(ast.Typed, children, children)
    return st.one_of(
        st.builds(ast.Compound, names, st.lists(args, min_size=1, max_size=3).map(tuple)),
        st.builds(
            lambda f, a, b: ast.Compound(f, (a, b)),
            st.sampled_from(BINARY + COMPARE + [","]),
            children,
            children,
        ),
        st.builds(lambda f, a: ast.Compound(f, (a,)), st.sampled_from(["-", "+"]), children),
        st.builds(
            ast.ListTerm, st.lists(args, min_size=1, max_size=3).map(tuple), st.none() | args
        ),
    )


terms = st.recursive(leaves, _compound, max_leaves=8)
heads = st.one_of(names.map(ast.Atom), terms.filter(lambda t: isinstance(t, ast.Compound)))
literals = st.one_of(
    terms.map(ast.Call),
    st.builds(ast.Query, terms, st.booleans()),
    terms.map(lambda t: ast.Query(t, negated=True, prolog=True)),
    st.builds(ast.Comparison, st.sampled_from(COMPARE), terms, terms),
)
properties = st.builds(ast.Property, plain, terms, st.lists(literals, max_size=2).map(tuple))
bodies = st.lists(literals, min_size=1, max_size=3).map(tuple)
metas = st.lists(
    st.builds(ast.MetaItem, plain, terms | st.builds(ast.Typed, terms, terms)), max_size=2
).map(tuple)
DECLARE = [
    "deduction",
    "import",
    "no",
    "part",
    "relation",
    "constraint",
    "function",
    "primitive",
    "profile",
    "task",
]


@st.composite
def declarations(draw) -> ast.Declaration:
    structured = terms.filter(lambda t: isinstance(t, (ast.Compound, ast.ListTerm)))
    strings = st.text(max_size=4).map(ast.String)
    subject = draw(st.one_of(names.map(ast.Atom), variables, strings, structured))
    body = tuple(draw(st.lists(literals | properties, max_size=3)))
    head = draw(st.none() | heads) if body else None
    return ast.Declaration(draw(st.sampled_from(DECLARE)), subject, draw(metas), body, head)


items = st.one_of(
    heads.map(lambda h: ast.Clause(h, (), "fact")),
    st.builds(lambda h, b: ast.Clause(h, b, "prolog", arrow=":-"), heads, bodies),
    st.builds(
        lambda h, b, a: ast.Clause(h, b, "paper", arrow=a),
        heads,
        bodies,
        st.sampled_from(["=>", "⇒"]),
    ),
    st.builds(
        lambda h, b, n, m: ast.Clause(h, b, "rule", name=n, meta=m), heads, bodies, names, metas
    ),
    declarations(),
    bodies.map(ast.Directive),
)


@FEW
@given(items)
def test_printed_item_reads_back_and_is_canonical(it: ast.Item) -> None:
    text = item(it)
    assert parse_text(text, "t.rules").items == (it,), text
    assert fmt(text) == text + "\n"


# --- (c) the same trees written sloppily, with comments ----------------------------------


@st.composite
def sloppy_files(draw) -> tuple[tuple[ast.Item, ...], str, list[str]]:
    tree = tuple(draw(st.lists(items, max_size=4)))
    writer = Sloppy(draw)
    text = writer._mark(draw(st.sampled_from(["", "%@\n", "\n/*@*/\n\n"])))
    text += "".join(writer.item(it) for it in tree)
    return tree, text, writer.marks


@FEW
@given(sloppy_files())
def test_sloppy_text_formats_to_the_same_tree_and_keeps_comments(case) -> None:
    # The writer brackets every operator term, so `a mod b` never starts a literal.
    tree, text, marks = case
    assert parse_text(text, "t.rules").items == tree, text  # the writer itself is right
    out = fmt(text)
    assert parse_text(out, "t.rules").items == tree, out
    assert fmt(out) == out
    for mark in marks:
        assert out.count(mark) == 1, (mark, out)


LONG = ["within-comfortable-reach", "forward-axis-of", "collision-free", "GoalPosition"]
long_leaves = st.sampled_from(LONG).map(lambda n: ast.Var(n) if n[0].isupper() else ast.Atom(n))
big_terms = st.recursive(leaves | long_leaves, _compound, max_leaves=30)
big_items = st.one_of(
    st.builds(
        lambda t, b: ast.Clause(ast.Compound("h", (t,)), b, "prolog", arrow=":-"),
        big_terms,
        st.lists(big_terms.map(ast.Call), min_size=1, max_size=3).map(tuple),
    ),
    st.builds(
        lambda h, b: ast.Clause(h, b, "rule", name="r"),
        heads,
        st.lists(big_terms.map(ast.Query), min_size=1, max_size=3).map(tuple),
    ),
    big_terms.map(
        lambda t: ast.Declaration("relation", ast.Compound("f", (t,)), (ast.MetaItem("doc", t),))
    ),
)


@FEW
@given(big_items)
def test_long_items_break_over_lines_and_read_back(it: ast.Item) -> None:
    text = item(it)
    assert parse_text(text, "t.rules").items == (it,), text
    assert fmt(text) == text + "\n"


def test_an_enormous_integer_is_a_diagnostic_not_a_crash() -> None:
    assert_total("p(" + "1" * 5000 + ").")
