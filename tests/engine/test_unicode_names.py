"""Predicate names and atoms outside ASCII (paper §2.3: any atom names a predicate): the
engine's generated code names its functions itself (``p17``, ``p17_c3``), so no name the
program chooses can break it: not ``'½'`` (not an identifier character), not ``'ﬁ'`` (which
Python's NFKC normalisation turns into ``fi``), not ``'<>'`` or ``'é'``.

Goals are compiled here as a clause of the program itself (``ask(X) :- 'é'(X).``) and run
through :meth:`Engine.solve`, so that what is tested is the engine itself; the property test
also types the goal through :meth:`Engine.solve_text`.
"""

from __future__ import annotations

import json
import re
from dataclasses import replace

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from posplan.cli.main import main
from posplan.compiler.compile import compile_text
from posplan.compiler.terms import Struct, Var
from posplan.dsl import spelling
from posplan.engine.codegen import INLINE_KEYS
from posplan.engine.engine import Engine, values_of
from posplan.engine.query import CompiledGoal
from posplan.errors import SourceError

pytestmark = pytest.mark.usefixtures("keep_recursion_limit")


def quoted(name: str) -> str:
    """``name`` as a quoted atom of a rule file, always quoted."""
    return spelling.quoted(name, "'")


def program(name: str, keys: list[str], rules: bool) -> str:
    """``'name'(key_i, i)`` for each key, as facts or as rules (`:- true`), then `ask/2`
    calling it with both arguments open.
    """
    body = " :- true" if rules else ""
    text = "no prelude.\n"
    text += "".join(f"{quoted(name)}({quoted(k)}, {i}){body}.\n" for i, k in enumerate(keys))
    return text + f"ask(K, N) :- {quoted(name)}(K, N).\n"


def ask(engine: Engine, key: str | None) -> list[tuple[object, object]]:
    """The answers of ``ask(key, N)`` (``ask(K, N)`` for None) as (K, N) pairs."""
    clause = next(c for c in engine.program.clauses if c.key == "ask/2")
    body = clause.body
    if key is not None:  # the same call with its first argument bound
        body = tuple(replace(lit, term=Struct(lit.term.name, (key, Var(1)))) for lit in body)
    head = Struct("posplan_goal", (Var(0), Var(1)))
    goal = replace(clause, key="posplan_goal/2", head=head, body=body, name=None)
    out = []
    for values in engine.solve(CompiledGoal(goal, (), "ask")):
        terms = values_of(values)
        out.append((key, terms[1]) if key is not None else (terms[0], terms[1]))
    return out


NAMES = st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=5)


@settings(
    max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    name=NAMES,
    keys=st.lists(NAMES, min_size=1, max_size=2 * INLINE_KEYS + 2, unique=True),
    rules=st.booleans(),
)
def test_any_unicode_predicate_name_and_atoms_answer_through_the_engine(name, keys, rules):
    assume(name != "ask")
    try:
        compiled = compile_text(program(name, keys, rules))
    except SourceError as e:  # `'$x'` is posplan's, `'is'` Prolog's: not the engine's concern
        assume(not {d.code for d in e.diagnostics} <= {"reserved-name", "redefined-builtin"})
        raise
    engine = Engine(compiled)
    assert all(re.fullmatch(r"p\d+", fname) for fname in engine.names.values())
    assert ask(engine, None) == [(k, i) for i, k in enumerate(keys)]
    for i, k in enumerate(keys):
        assert ask(engine, k) == [(k, i)]
    missing = "".join(keys) + "?"  # longer than every key: none of them
    assert ask(engine, missing) == []
    # And as a goal typed by a user, the name and a key quoted in it.
    last = len(keys) - 1
    goal = f"{quoted(name)}({quoted(keys[last])}, N)"
    assert [s["N"] for s in engine.solve_text(goal)] == [str(last)]


@pytest.mark.parametrize("rules", [False, True])
@pytest.mark.parametrize(
    ("name", "n"),
    [
        ("½", 1),
        ("½", INLINE_KEYS + 4),
        ("ﬁ", 3),
        ("ﬁ", INLINE_KEYS + 4),
        ("é", 2),
        ("<>", 2),
        ("é", INLINE_KEYS + 1),
        ("<>", INLINE_KEYS + 1),
        ("a b", INLINE_KEYS + 1),
    ],
)
def test_the_names_that_broke_the_generated_code(name, n, rules):
    keys = [f"k{i}" for i in range(n)]
    engine = Engine(compile_text(program(name, keys, rules)))
    assert ask(engine, None) == [(k, i) for i, k in enumerate(keys)]
    assert ask(engine, keys[-1]) == [(keys[-1], n - 1)]


def test_posplan_query_answers_a_file_with_unicode_predicate_names(tmp_path, capsys):
    keys = [f"k{i}" for i in range(INLINE_KEYS + 4)]
    text = "".join(f"'½'({k}, {i}).\n" for i, k in enumerate(keys))  # a table of facts
    text += "".join(f"'∑ü'({k}, {i}) :- true.\n" for i, k in enumerate(keys))  # code
    text += "'½'(solo).\n"
    path = tmp_path / "unicode.rules"
    path.write_text(text, encoding="utf-8")
    status = main(["query", str(path), "'½'(k9, N), '∑ü'(K, N), '½'(X)", "--json"])
    out, err = capsys.readouterr()
    assert (status, err) == (0, "")
    assert [json.loads(line) for line in out.splitlines()] == [{"N": "9", "K": "k9", "X": "solo"}]
