"""Program JSON from someone else (DESIGN.md §5 offers it to other planners) is untrusted:
loading and querying a crafted program never runs its text as code, and anything that is not
a program posplan could have written is one :class:`ProgramFormatError` naming the file and
the field, exit 2. The hypothesis suite mutates every field of a real compiled program.
"""

from __future__ import annotations

import copy
import json
import math
import os
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from posplan.compiler.compile import compile_text
from posplan.compiler.json_io import (
    ProgramFormatError,
    program_from_json,
    program_to_json,
    read_program_file,
)
from posplan.compiler.program import Program
from posplan.engine.engine import Engine
from posplan.engine.errors import Budgets
from posplan.errors import PosplanError, UsageError

RULES = """no prelude.
app([], L, L).
app([H|T], L, [H|R]) :- app(T, L, R).
len([], 0).
len([_|T], N) :- len(T, M), N is M + 1.
lonely(X) :- app(X, _, [a, "s", 2.5]), \\+ (len(X, N), N > 1).
colour(red). colour(green). colour(blue). colour('é'). colour(f(x)). colour(1).
colour(2). colour(3). colour(4). colour(5).
:- dynamic seen/1.
"""
GOALS = ("app(X, Y, [1, 2])", "lonely(X)", "colour(C)", "seen(X)", "true")


@pytest.fixture(autouse=True)
def _no_cache(monkeypatch):
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")


@pytest.fixture(scope="module")
def document() -> dict[str, Any]:
    return json.loads(
        json.dumps(program_to_json(compile_text(RULES, "lib.rules", use_cache=False)))
    )


@pytest.fixture(scope="module")
def sentinel(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("hostile") / "SENTINEL"


def payloads(sentinel: Path) -> list[str]:
    """Python that creates the sentinel, in the shapes it could be spliced in."""
    call = f"__import__('os').system('touch {sentinel}')"
    return [call, f"0 or {call}", f"x)\n{call}\n(", f"'+{call}+'", f"{call}#", "v0; " + call]


def query_all(program: Program) -> None:
    """Compile the program's Horn part and ask each goal for a few solutions: a loaded
    program must answer, or fail with posplan's own error.
    """
    engine = Engine(program, Budgets(steps=20_000, depth=200, seconds=2))
    for goal in GOALS:
        try:
            for i, _ in enumerate(engine.solve_text(goal)):
                if i > 3:
                    break
        except PosplanError:
            pass


def load_and_query(data: Any) -> Program | None:
    try:
        program = program_from_json(data, "prog.json")
    except ProgramFormatError as exc:
        message = str(exc)
        assert message.startswith("prog.json: ") and "\n" not in message, message
        return None
    query_all(program)
    return program


# --- the attacks the issue names -----------------------------------------------------------


def clause_of(document: dict[str, Any], key: str) -> dict[str, Any]:
    return next(c for c in document["clauses"] if c["key"] == key)


def test_a_code_payload_for_a_variable_slot_is_refused(document, sentinel):
    for payload in payloads(sentinel):
        data = copy.deepcopy(document)
        clause = clause_of(data, "app/3")
        clause["head"]["args"][1] = {"var": payload}
        with pytest.raises(ProgramFormatError) as info:
            program_from_json(data, "prog.json")
        assert str(info.value) == (
            "prog.json: clauses[0].head.args[1].var: a variable slot must be an integer "
            f"from 0 to 0, not {json.dumps(payload)[:57]}..."
        )
        assert not sentinel.exists()


def test_a_code_payload_for_a_clause_id_is_refused(document, sentinel):
    data = copy.deepcopy(document)
    data["clauses"][5]["id"] = payloads(sentinel)[0]
    with pytest.raises(ProgramFormatError, match=r"prog.json: clauses\[5\].id: a clause id must"):
        program_from_json(data, "prog.json")
    assert not sentinel.exists()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: clause_of(d, "app/3").update(id=1), "clauses[0].id: clause 0 must have id 0"),
        (lambda d: clause_of(d, "app/3").update(key="app/2"), 'the head\'s key is "app/3"'),
        (
            lambda d: d["clauses"][3]["head"]["args"].__setitem__(1, {"var": -1}),
            "a variable slot must be an integer from 0 to",
        ),
        (
            lambda d: d["clauses"][3]["head"]["args"].__setitem__(1, {"var": 10**30}),
            "a variable slot must be an integer from 0 to",
        ),
        (
            lambda d: d["clauses"][3]["head"]["args"].__setitem__(1, {"var": True}),
            "a variable slot must be an integer from 0 to",
        ),
        (lambda d: d["index"]["app/3"]["clauses"].append(999), 'index["app/3"].clauses[2]'),
        (lambda d: d["index"]["app/3"]["clauses"].reverse(), 'index["app/3"].clauses: must be'),
        (lambda d: d["index"].update({"p/99999999": d["index"]["app/3"]}), 'index["p/99999999"]'),
        (lambda d: d["dynamic"].append("seen/99999999"), "an arity up to 1024"),
        (lambda d: d["dynamic"].append("__import__('os')"), "is not name/arity"),
        (
            lambda d: clause_of(d, "app/3")["body"].append(
                {
                    "kind": "goal",
                    "term": {"f": "nowhere", "args": [1]},
                    "negated": False,
                    "origin": ["x", 1, 1],
                }
            ),
            'calls "nowhere/1", which the program neither defines',
        ),
        (
            lambda d: d["clauses"][3]["body"][1].update(kind="wish"),
            "a literal kind must be one of query, goal",
        ),
        (
            lambda d: d["clauses"][3]["body"][1]["term"].update(f="system"),
            "must be a built-in such as",
        ),
        (lambda d: clause_of(d, "app/3").update(extra=1), 'unknown key "extra"'),
        (
            lambda d: clause_of(d, "app/3").update(comfort=math.nan),
            "a comfort cost must be a finite",
        ),
        (
            lambda d: clause_of(d, "app/3").update(comfort=10**400),
            "a comfort cost must be a finite",
        ),
        (
            lambda d: clause_of(d, "app/3").update(head={"f": "app", "args": []}),
            "a compound term has at least one argument",
        ),
        (
            lambda d: clause_of(d, "app/3").update(head={"var": 0}),
            "must be an atom or a compound term",
        ),
        (lambda d: clause_of(d, "app/3").update(key="\ud800"), "not a lone surrogate"),
        (lambda d: d.update(profile_names=["weak"]), 'no profile "weak" is defined'),
    ],
    ids=[
        "wrong-id",
        "wrong-key",
        "negative-slot",
        "huge-slot",
        "bool-slot",
        "index-past-end",
        "index-out-of-order",
        "index-arity-bomb",
        "dynamic-arity-bomb",
        "dynamic-payload",
        "unknown-predicate",
        "unknown-kind",
        "unknown-builtin",
        "extra-key",
        "nan-comfort",
        "huge-comfort",
        "empty-compound",
        "variable-head",
        "surrogate",
        "unknown-profile",
    ],
)
def test_each_inconsistency_is_named(document, edit, message):
    data = copy.deepcopy(document)
    edit(data)
    with pytest.raises(ProgramFormatError) as info:
        program_from_json(data, "prog.json")
    assert message in str(info.value) and str(info.value).startswith("prog.json: ")
    assert info.value.exit_code == 2


def test_deep_nesting_is_refused_without_exhausting_the_stack(document):
    data = copy.deepcopy(document)
    deep: Any = "x"
    for _ in range(100_000):
        deep = {"f": "f", "args": [deep]}
    clause_of(data, "app/3")["head"]["args"][0] = deep
    with pytest.raises(ProgramFormatError, match="nest"):
        program_from_json(data, "prog.json")


def test_a_program_file_is_read_through_input_files(tmp_path, document, monkeypatch):
    good = tmp_path / "prog.json"
    good.write_text(json.dumps(document), "utf-8")
    program = read_program_file(good)
    assert [s["C"] for s in Engine(program).solve_text("colour(C)")][:2] == ["red", "green"]
    with pytest.raises(UsageError, match="not a regular file"):
        read_program_file("/dev/zero")
    with pytest.raises(UsageError, match="is a folder"):
        read_program_file(tmp_path)
    monkeypatch.setenv("POSPLAN_MAX_PROGRAM_MB", "0.001")
    with pytest.raises(UsageError, match="POSPLAN_MAX_PROGRAM_MB"):
        read_program_file(good)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"format": ', "prog.json:1:12: not JSON: Expecting value"),
        ("[" * 100_000, "prog.json: the JSON nests too deeply to read"),
        ('{"format": NaN}', "NaN is not a number in a program"),
        ('{"format": "posplan.program/1", "clauses": 1' + "0" * 5000 + "}", "prog.json: "),
        ("[]", "prog.json: not a compiled posplan program"),
    ],
    ids=["truncated", "deep", "nan", "huge-int", "not-an-object"],
)
def test_a_broken_program_file_is_named(tmp_path, text, message):
    path = tmp_path / "prog.json"
    path.write_text(text, "utf-8")
    with pytest.raises(ProgramFormatError) as info:
        read_program_file(path)
    assert str(info.value).startswith(str(path).replace("prog.json", "")) and message.replace(
        "prog.json", ""
    ) in str(info.value)


# --- every field mutated ---------------------------------------------------------------------


def paths_of(node: Any, path: tuple = ()) -> list[tuple]:
    """The path of every value in a JSON document (keys and indexes from the top)."""
    out = [path]
    if isinstance(node, dict):
        for key, value in node.items():
            out.extend(paths_of(value, (*path, key)))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out.extend(paths_of(value, (*path, i)))
    return out


def hostile_values(sentinel: Path) -> st.SearchStrategy[Any]:
    code = st.sampled_from(payloads(sentinel))
    scalar = st.one_of(
        code,
        st.integers(min_value=-(10**40), max_value=10**40),
        st.sampled_from([0, 1, 2, -1, 2**31, 2**63, math.nan, math.inf, -0.0, 1e308]),
        st.booleans(),
        st.none(),
        st.text(max_size=8),
        st.sampled_from(["é", "½", "ﬁ", "<>", "\x00", "\x1b[2J", "\ud800", "[]", "$neg1/0"]),
        st.floats(allow_nan=True, allow_infinity=True),
    )
    return st.recursive(
        scalar,
        lambda inner: st.one_of(
            st.lists(inner, max_size=3),
            st.dictionaries(
                st.sampled_from(["var", "f", "args", "str", "list", "tail"]), inner, max_size=3
            ),
        ),
        max_leaves=6,
    )


def mutate(document: dict[str, Any], path: tuple, how: str, value: Any) -> dict[str, Any]:
    data = copy.deepcopy(document)
    if not path:
        return value if how == "replace" else data
    parent = data
    for step in path[:-1]:
        parent = parent[step]
    last = path[-1]
    if how == "replace":
        parent[last] = value
    elif how == "delete":
        del parent[last]
    elif how == "extra" and isinstance(parent[last], dict):
        parent[last][value if isinstance(value, str) else "extra"] = value
    elif how == "extra" and isinstance(parent[last], list):
        parent[last].append(value)
    return data


def test_every_field_mutated_loads_or_is_named_and_never_runs_code(document, sentinel):
    paths = paths_of(document)

    @settings(
        max_examples=400,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(
        st.sampled_from(paths),
        st.sampled_from(["replace", "replace", "delete", "extra"]),
        hostile_values(sentinel),
    )
    def check(path, how, value):
        load_and_query(mutate(document, path, how, value))
        assert not sentinel.exists(), f"code ran: {path} {how} {value!r}"

    check()


def test_code_in_every_atom_and_functor_is_only_ever_data(document, sentinel):
    """Atoms and functors may be any text, so these programs load: the engine must treat
    the text as data when it compiles and runs them.
    """
    paths = [
        p
        for p in paths_of(document)
        if p
        and p[0] == "clauses"
        and isinstance(_at(document, p), str)
        and ("head" in p or "term" in p)
    ]
    names = st.one_of(st.sampled_from(payloads(sentinel)), st.text(max_size=6))

    @settings(
        max_examples=150,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow],
    )
    @given(
        st.lists(st.sampled_from(paths), min_size=1, max_size=4, unique=True),
        st.lists(names, min_size=4, max_size=4),
    )
    def check(chosen, texts):
        data = copy.deepcopy(document)
        for path, text in zip(chosen, texts):
            _set(data, path, text)
        load_and_query(data)
        assert not sentinel.exists(), f"code ran: {chosen} {texts!r}"

    check()


def _at(node: Any, path: tuple) -> Any:
    for step in path:
        node = node[step]
    return node


def _set(node: Any, path: tuple, value: Any) -> None:
    _at(node, path[:-1])[path[-1]] = value


def test_the_unmutated_document_loads_and_answers(document):
    program = load_and_query(document)
    assert program is not None and program_to_json(program) == document
    assert os.environ.get("POSPLAN_NO_CACHE") == "1"
