"""A compiled Program as JSON and back (``posplan compile -o program.json``, DESIGN.md §5):
the round trip is exact, term kinds stay distinct, and anything else is refused clearly.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from posplan.compiler.compile import compile_rules, compile_text
from posplan.compiler.imports import stdlib_dir
from posplan.compiler.json_io import (
    FORMAT,
    ProgramFormatError,
    program_from_json,
    program_to_json,
    term_from_json,
    term_to_json,
)
from posplan.compiler.profiles import apply_profiles
from posplan.compiler.program import Program
from posplan.compiler.terms import Str, Struct, Var
from posplan.errors import PosplanError

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "paper_rules" / "paper.rules"

TERMS = r"""no prelude.
% Every kind of term the compiler produces.
t('hello world').
t('it''s').
t('a\\b').
t('Upper').
t('').
t("a string").
t("with \"quotes\"").
t("").
t(42).
t(-7).
t(123456789012345678901234567890).
t(2.5e-07).
t(1.0).
t(-2.5).
t(-0.0).
t(1.5e300).
t([]).
t([a, 1, "s", 2.0]).
t([H | T]) :- t(H), t(T).
t(f(g(h(x)), [y | _], k(_, _X, _X))).
t(- 1).
t(x + y * z).
t(N) :- N is 3 mod 2, N =\= 0.
t(X) :- \+ (t(X), X = 1).
"""

EXTRAS = """
rule stand_reach [comfort = 3, doc = "keep the back straight"]:
    achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
rule bend_reach [comfort = 1, tags = [bending]]:
    happen(move(Ag, Ag.waist, Ag.right_hand, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
profile weak-waist [doc = "avoids bending"]: bending + 10, stand_reach = 0.5.
deduction stacked: on-top-of(A, B), on-top-of(B, C) => above(A, C).
task fetch(Ag, Obj): ?goal-position-of(Obj, P),
    achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]), T2 - T1 >= 0.5.
primitive push(Ag: agent, Hand: part, Obj: object) [duration = 1.5, part = Hand]:
    initiates moved(Obj) if ?holding(Ag, Hand, Obj), terminates resting(Obj).
:- dynamic seen/1.
"""


@pytest.fixture(autouse=True)
def _no_cache(monkeypatch):
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")


def round_trip(program: Program) -> Program:
    return program_from_json(json.loads(json.dumps(program_to_json(program))))


def assert_exact(program: Program) -> Program:
    back = round_trip(program)
    assert back == program
    # `==` says 1 == 1.0; the JSON text does not, so compare it too.
    assert json.dumps(program_to_json(back)) == json.dumps(program_to_json(program))
    return back


def kinds_of(term):
    """``term`` with the Python type of every leaf, so that ints, floats, atoms and strings
    cannot be confused by a comparison.
    """
    if isinstance(term, Struct):
        return ("struct", term.name, tuple(kinds_of(a) for a in term.args))
    return (type(term).__name__, term)


def test_paper_rules_with_prelude():
    program = compile_rules([PAPER], use_cache=False)
    assert len(program.sources) == 2 and program.primitives and program.deductions
    back = assert_exact(program)
    goal = program.clause_named("reach_far").body[2].term
    assert [c.name for c in back.candidates(goal)] == ["horizontal_reach"]
    assert dict(back.index) == dict(program.index)


@pytest.mark.parametrize("path", sorted(stdlib_dir().glob("*.rules")), ids=lambda p: p.name)
def test_every_standard_file(path):
    assert_exact(compile_rules([path], use_cache=False))


def test_every_term_kind():
    program = compile_text(TERMS, "terms.rules", use_cache=False)
    back = assert_exact(program)
    heads = [kinds_of(c.head.args[0]) for c in back.clauses if c.key == "t/1"]
    assert heads == [kinds_of(c.head.args[0]) for c in program.clauses if c.key == "t/1"]
    leaves = [h[1] if h[0] != "struct" else None for h in heads]
    assert ("str", "hello world") in heads and ("str", "it's") in heads
    assert ("Str", Str("a string")) in heads and ("Str", Str("")) in heads
    assert ("int", 42) in heads and ("int", -7) in heads
    assert ("float", 2.5e-07) in heads and ("float", 1.0) in heads and ("int", 1) not in heads
    assert 123456789012345678901234567890 in leaves and 1.5e300 in leaves
    # An atom and the string of the same text stay apart.
    assert term_from_json(term_to_json("a")) == "a"
    assert term_from_json(term_to_json(Str("a"))) == Str("a")
    assert term_to_json(Var(3)) == {"var": 3} and term_to_json(1.0) == 1.0
    nested = next(c for c in back.clauses if kinds_of(c.head.args[0])[:2] == ("struct", "f"))
    assert sorted(nested.var_names) == ["_", "_", "_X"]
    x = Var(nested.var_names.index("_X"))
    k = nested.head.args[0].args[2]
    assert k.args[1:] == (x, x) and isinstance(k.args[0], Var) and k.args[0] != x


def test_float_keeps_its_kind_in_json_text():
    program = compile_text("no prelude.\nn(1.0).\nn(1).\nn(2.5e-07).\n", use_cache=False)
    text = json.dumps(program_to_json(program))
    back = program_from_json(json.loads(text))
    assert [kinds_of(c.head.args[0]) for c in back.clauses] == [
        ("float", 1.0),
        ("int", 1),
        ("float", 2.5e-07),
    ]
    # The float and the integer are different first-argument keys.
    assert set(back.index["n/1"].by_first) == {"n:1.0", "n:1", "n:2.5e-07"}


def test_profiles_tasks_deductions_and_dynamic():
    program = compile_text(EXTRAS, "extras.rules", use_cache=False)
    back = assert_exact(program)
    assert back.profiles == program.profiles and set(back.profiles) == {"weak-waist"}
    assert back.tasks == program.tasks and set(back.tasks) == {"fetch/2"}
    assert [d.name for d in back.deductions] == ["carried", "stacked"]
    assert back.primitives["push/3"].effects == program.primitives["push/3"].effects
    assert back.dynamic == frozenset({"seen/1"})
    assert dict(back.clause_named("stand_reach").meta)["doc"] == Str("keep the back straight")
    weak = apply_profiles(program, ("weak-waist",))
    weak_back = assert_exact(weak)
    assert weak_back.profile_names == ("weak-waist",)
    assert [c.comfort for c in weak_back.clauses] == [0.5, 11.0]


# --- refusing what is not a program ------------------------------------------------------


@pytest.fixture(scope="module")
def document():
    return program_to_json(compile_text(EXTRAS, "extras.rules", use_cache=False))


@pytest.mark.parametrize(
    "data",
    [{}, {"format": "posplan.program/2"}, {"format": None}, [], "posplan.program/1"],
    ids=["empty", "other-version", "null", "list", "string"],
)
def test_wrong_format(data):
    with pytest.raises(ProgramFormatError) as info:
        program_from_json(data)
    assert str(info.value) == (
        f"<program>: not a compiled posplan program (expected format {FORMAT})"
    )
    assert isinstance(info.value, PosplanError) and info.value.exit_code == 2


def test_wrong_format_keeps_the_document(document):
    data = dict(document, format="posplan.ast/1")
    with pytest.raises(ProgramFormatError, match="expected format posplan.program/1"):
        program_from_json(data)


def broken(document, edit):
    data = copy.deepcopy(document)
    edit(data)
    return data


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["clauses"][0].pop("key"), 'clauses[0]: missing key "key"'),
        (lambda d: d["clauses"][0].update(body=5), "clauses[0].body: must be an array, not an"),
        (lambda d: d["clauses"][0]["body"][0].pop("term"), 'body[0]: missing key "term"'),
        (
            lambda d: d["clauses"][0]["body"][0].update(origin=[1]),
            "clauses[0].body[0].origin: an origin is [file, line, column], not [1]",
        ),
        (lambda d: d["clauses"][0].update(head=[1]), "clauses[0].head: not a term: [1]"),
        (lambda d: d["clauses"][0].update(head=None), "clauses[0].head: not a term: null"),
        (lambda d: d["clauses"][0].update(head=True), "clauses[0].head: not a term: true"),
        (lambda d: d["clauses"][0].update(head={"g": 1}), 'clauses[0].head: not a term: {"g": 1}'),
        (lambda d: d["clauses"][0].update(head={"f": "x"}), 'clauses[0].head: missing key "args"'),
        (lambda d: d.pop("index"), 'extras.json: missing key "index"'),
        (
            lambda d: d["profiles"]["weak-waist"].update(adjustments=[["x"]]),
            'profiles["weak-waist"].adjustments[0]: an adjustment is [target, op, amount]',
        ),
    ],
    ids=[
        "no-key",
        "body-not-a-list",
        "literal-without-term",
        "short-origin",
        "list-term",
        "null-term",
        "bool-term",
        "unknown-term",
        "compound-without-args",
        "no-index",
        "short-adjustment",
    ],
)
def test_malformed_document(document, edit, message):
    with pytest.raises(ProgramFormatError) as info:
        program_from_json(broken(document, edit), "extras.json")
    assert message in str(info.value)
    assert str(info.value).startswith("extras.json: ")
    assert info.value.render().startswith("error: ")


def test_unknown_literal_kind_is_refused(document):
    data = broken(document, lambda d: d["clauses"][0]["body"][0].update(kind="wish"))
    with pytest.raises(ProgramFormatError, match="wish"):
        program_from_json(data)
