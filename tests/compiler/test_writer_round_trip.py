"""The one term writer (posplan/compiler/writer.py) writes what its readers read back.

Any compiled term (atoms of any characters, numbers, strings, nested compounds, lists with
tails, variables) written in posplan notation (:func:`rules_text`) reads back through posplan's
own parser as the same term; written in Prolog notation (:func:`term_text`, as ``writeq``
writes it, and portable as the export writes clauses) it reads back through SWI-Prolog as the
same term. posplan has no reader of Prolog notation of its own: its parser reads posplan
notation, where ``-(1)`` and a bare ``+`` mean something else than in ``writeq``'s output.
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from posplan.compiler.lower import ClauseScope
from posplan.compiler.terms import CONS, NIL, PART, Str, Struct, Term, Var, make_list
from posplan.compiler.writer import INFIX, rules_text, term_text
from posplan.dsl import ast
from posplan.dsl.parser import parse_source
from posplan.dsl.source import Source

#: Atoms that earlier quoters, or the lexer, treat specially.
ODD_ATOMS = [
    *("", "[]", "[|]", "{}", "!", ";", ",", "|", ".", "_", "A", "_x", "$t", PART, "a.b"),
    *("not", "is", "mod", "rem", "if", "and", "rule", "import", "true", "fail"),
    *("+", "-", "*", "/", "//", "**", "^", "=", "<", "=<", "\\+", "\\", "=..", ":-", "?"),
    *("/*", "*/", "%", "#", "=>", "'", '"', "''", "\\'", "don't", "a\\b", "a b"),
    *("a-b", "a-1", "a--b", "-a", "a-", "a-B", "within-view-of", "aB_1", "x1"),
    *("\n", "\t", "\r", "\x00", "\x01", "\x1b", "\x7f", "\x85", "\xa0", "\u2028", "\ufeff"),
    *("é", "éa", "aé", "ß", "ª", "ǅa", "Éa", "中", "a½", "a²", "aʰ", "e\u0301", "😀"),
]

# Any character a Python string holds but a lone surrogate, which no file or JSON text
# encoded in UTF-8 can carry.
_CHARS = st.characters(exclude_categories=("Cs",))
atoms = st.one_of(st.sampled_from(ODD_ATOMS), st.text(_CHARS, max_size=5))
numbers = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, -0.0, 1e16, 1e22, 5e-324, 1.5e-7, 0.1, -2.5, 1e300]),
)
variables = st.builds(Var, st.sampled_from([0, 1, 2, 3, 25, 26, 27, 52]))
leaves = st.one_of(atoms, numbers, st.builds(Str, st.text(_CHARS, max_size=5)), variables)


def _compounds(children: st.SearchStrategy[Term]) -> st.SearchStrategy[Term]:
    args = st.lists(children, min_size=1, max_size=3).map(tuple)
    infix = st.tuples(st.sampled_from(sorted(INFIX)), st.tuples(children, children))
    lists = st.builds(make_list, st.lists(children, max_size=3), st.one_of(st.just(NIL), children))
    return st.one_of(
        st.builds(Struct, atoms, args),
        infix.map(lambda p: Struct(*p)),
        st.builds(lambda a, b: Struct(PART, (a, b)), children, children),
        lists,
    )


terms = st.recursive(leaves, _compounds, max_leaves=12)


def canonical(t: Term) -> object:
    """``t`` with its variables numbered by first appearance, numbers tagged by type (so
    that ``1``, ``1.0`` and ``-0.0`` stay apart) and everything else as plain tuples.
    """
    seen: dict[int, int] = {}

    def walk(x: Term) -> object:
        if isinstance(x, Var):
            return ("var", seen.setdefault(x.slot, len(seen)))
        if isinstance(x, Struct):
            return ("f", x.name, tuple(walk(a) for a in x.args))
        if isinstance(x, Str):
            return ("str", x.value)
        if isinstance(x, float):
            return ("float", x.hex())
        if isinstance(x, int):
            return ("int", x)
        return ("atom", x)

    return walk(t)


def read_rules_term(text: str) -> Term:
    """The term that posplan's parser reads from ``text``, as the argument of a fact."""
    [fact] = parse_source(Source("<term>", f"t({text}).\n")).items
    assert isinstance(fact, ast.Clause) and isinstance(fact.head, ast.Compound)
    [arg] = fact.head.args
    return ClauseScope().term(arg)


@settings(
    max_examples=400,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(terms)
def test_posplan_notation_reads_back_through_posplan_s_parser(t: Term):
    text = rules_text(t)
    assert canonical(read_rules_term(text)) == canonical(t), text


@pytest.mark.parametrize(
    ("term", "text"),
    [
        ("within-view-of", "within-view-of"),
        ("not", "'not'"),
        ("é", "'é'"),
        ("a-1", "'a-1'"),
        ("[]", "[]"),
        ("line\nbreak\r", "'line\\nbreak\\r'"),
        (Struct("not", ("x",)), "not(x)"),
        (Struct("[]", (1,)), "'[]'(1)"),
        (Struct("-", (1,)), "'-'(1)"),
        (Struct("-", (Struct("-", ("a", "b")), -1)), "(a - b) - -1"),
        (Struct(PART, (Var(0), "right_hand")), "_A.right_hand"),
        (Struct(PART, ("Bob", "hand")), "'$part'('Bob', hand)"),
        (make_list([1, 2.5], Var(1)), "[1, 2.5 | _B]"),
        (Str('say "hi"'), '"say \\"hi\\""'),
    ],
)
def test_posplan_notation_spells_as_a_rule_file_does(term: Term, text: str):
    assert rules_text(term) == text


# Reads each line (a term's text as a list of character codes, so that no text can break the
# reading), and prints the term it reads as JSON, atoms and strings as character codes.
SWIPL_READER = r"""
:- initialization(main, main).
main :- read_term(user_input, Codes, []),
    ( Codes == end_of_file -> true
    ; string_codes(S, Codes),
      ( catch(term_string(T, S), _, fail) -> term_variables(T, Vs), enc(T, Vs)
      ; write('"unreadable"') ),
      nl, main ).
enc(T, Vs) :- var(T), !, nth0(I, Vs, V), V == T, !, format('{"var":~d}', [I]).
enc(T, _) :- T == [], !, write('{"atom":[91,93]}').
enc(T, _) :- atom(T), !, atom_codes(T, C), format('{"atom":~w}', [C]).
enc(T, _) :- string(T), !, string_codes(T, C), format('{"str":~w}', [C]).
enc(T, _) :- integer(T), !, format('{"int":"~d"}', [T]).
enc(T, _) :- float(T), !, format('{"float":"~w"}', [T]).
enc(T, Vs) :- compound_name_arguments(T, N, As), ( N == [] -> C = [91,93] ; atom_codes(N, C) ),
    format('{"f":~w,"args":[', [C]), enc_args(As, Vs), write(']}').
enc_args([], _).
enc_args([A], Vs) :- !, enc(A, Vs).
enc_args([A|As], Vs) :- enc(A, Vs), write(','), enc_args(As, Vs).
"""


def _decode(d: object) -> Term:
    assert isinstance(d, dict), d
    if "var" in d:
        return Var(d["var"])
    if "atom" in d:
        return "".join(map(chr, d["atom"]))
    if "str" in d:
        return Str("".join(map(chr, d["str"])))
    if "int" in d:
        return int(d["int"])
    if "float" in d:
        text = d["float"]
        specials = {"1.0Inf": math.inf, "-1.0Inf": -math.inf}
        return specials[text] if text in specials else float(text)
    return Struct("".join(map(chr, d["f"])), tuple(_decode(a) for a in d["args"]))


def swipl_read(swipl: str, texts: list[str], folder: Path) -> list[Term | None]:
    """What SWI-Prolog reads from each text (None where it cannot read it)."""
    reader = folder / "reader.pl"
    reader.write_text(SWIPL_READER, encoding="utf-8")
    lines = "".join(f"{[ord(c) for c in f't({text})']}.\n" for text in texts)
    done = subprocess.run(
        [swipl, "-q", str(reader)], input=lines, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr
    out = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(out) == len(texts)
    return [None if d == "unreadable" else _decode(d).args[0] for d in out]  # type: ignore[union-attr]


@settings(
    max_examples=6,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(st.lists(terms, min_size=60, max_size=60))
def test_prolog_notation_reads_back_through_swipl(swipl: str, tmp_path: Path, sample):
    texts = [term_text(t) for t in sample] + [term_text(t, portable=True) for t in sample]
    read = swipl_read(swipl, texts, tmp_path)
    for t, text, back in zip(sample + sample, texts, read):
        assert back is not None, f"SWI-Prolog cannot read {text!r}"
        assert canonical(back) == canonical(t), text


def test_the_odd_atoms_read_back_through_swipl(swipl: str, tmp_path: Path):
    sample: list[Term] = [*ODD_ATOMS, Struct("f", tuple(ODD_ATOMS)), math.inf, -math.inf]
    sample += [Struct(a, (1,)) for a in ODD_ATOMS if a]
    sample.append(Struct(CONS, ("a", "b")))
    texts = [term_text(t) for t in sample] + [term_text(t, portable=True) for t in sample]
    for t, text, back in zip(sample + sample, texts, swipl_read(swipl, texts, tmp_path)):
        assert back is not None and canonical(back) == canonical(t), text
