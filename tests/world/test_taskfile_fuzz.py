"""Property tests: every field of the example task files, mutated (types, magnitudes, Unicode,
missing and extra keys), either loads or fails with one :class:`TaskError` that names the file
and the field, and renders without a traceback or a raw control character.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import tomllib
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from posplan.cli.main import main
from posplan.world.task import Task
from posplan.world.taskfile import load_task
from posplan.world.validation import TaskError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TASK_FILES = sorted(EXAMPLES.glob("*/*.toml"))
RAW_CONTROL = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")

# -- writing TOML back (tomllib only reads) -------------------------------------------------

_BARE = re.compile(r"[A-Za-z0-9_-]+\Z")


def _key(k: str) -> str:
    return k if _BARE.match(k) else _string(k)


def _string(s: str) -> str:
    # JSON's escapes are TOML's, but for DEL, which TOML wants escaped too.
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007F")


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        )
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dump(doc: dict[str, Any], prefix: str = "") -> str:
    """TOML text for ``doc``: scalars and inline values first, then tables and arrays of
    tables (``[[object]]``, ``[[object.part]]``)."""
    head = [
        f"{_key(k)} = {_value(v)}"
        for k, v in doc.items()
        if not isinstance(v, dict) and not _is_table_array(v)
    ]
    out = ["\n".join(head)] if head else []
    for k, v in doc.items():
        name = f"{prefix}{_key(k)}"
        if isinstance(v, dict):
            out.append(f"[{name}]\n" + dump(v, name + "."))
        elif _is_table_array(v):
            out.extend(f"[[{name}]]\n" + dump(x, name + ".") for x in v)
    return "\n".join(out) + "\n"


# -- mutations -------------------------------------------------------------------------------


def leaves(doc: Any, path: tuple = ()) -> list[tuple]:
    """Every path to a value in ``doc`` (keys and list indices), tables included."""
    out = [path] if path else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += leaves(v, (*path, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += leaves(v, (*path, i))
    return out


def tables(doc: Any, path: tuple = ()) -> list[tuple]:
    out = [path] if isinstance(doc, dict) else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += tables(v, (*path, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += tables(v, (*path, i))
    return out


def get(doc: Any, path: tuple) -> Any:
    for p in path:
        doc = doc[p]
    return doc


scalars = st.one_of(
    st.booleans(),
    st.integers(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.sampled_from([0, -1, 10**20, 10**400, 2**63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 1e200, 1e-200, 5e-324, 0.0, -0.0, 1e4, 0.0005, 3.0, 100.0]),
    st.text(max_size=12),
    st.sampled_from(
        [
            "",
            "agent",
            "table",
            "block",
            "\x1b[2J",
            "\x00",
            "\u202e",
            "é",
            "ﬁ",
            "male",
            "female",
            "pick-up(agent, block)",
            "scipy-ik",
            "x.obj",
        ]
    ),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)


@st.composite
def mutated(draw: st.DrawFn, doc: dict[str, Any]) -> dict[str, Any]:
    """``doc`` with one to three of: a value replaced, a key removed, a key added, a number
    scaled by a large or small factor.
    """
    doc = json.loads(json.dumps(doc))  # a deep copy (the example files hold no dates)
    for _ in range(draw(st.integers(1, 3))):
        # Values and magnitudes more often than keys: a new key fails at once.
        kind = draw(st.sampled_from(["replace", "replace", "scale", "scale", "remove", "add"]))
        paths = leaves(doc)
        if kind == "add" or not paths:
            table = get(doc, draw(st.sampled_from(tables(doc))))
            table[draw(st.text(min_size=1, max_size=8))] = draw(values)
            continue
        path = draw(st.sampled_from(paths))
        parent, last = get(doc, path[:-1]), path[-1]
        if kind == "remove":
            del parent[last]
        elif kind == "scale" and isinstance(parent[last], int | float):
            factor = draw(st.sampled_from([-1, 10, 1e3, 1e6, 1e200, 1e-6, 10**30]))
            parent[last] = parent[last] * factor
        else:
            parent[last] = draw(values)
    return doc


def check_outcome(path: Path) -> Task | TaskError:
    """Load ``path``; anything but a task or one well-formed :class:`TaskError` fails."""
    try:
        return load_task(path)
    except TaskError as error:
        message = str(error)
        assert message.startswith(f"{path}:"), message
        named = error.field or error.entry or error.line is not None
        assert named or "4,300 digits" in message, message
        assert error.exit_code == 2
        rendered = error.render()
        assert not RAW_CONTROL.search(rendered), rendered
        assert len(rendered.splitlines()) <= 4, rendered
        return error


@pytest.mark.parametrize("example", TASK_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_mutated_example_loads_or_names_its_field(example, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    for other in example.parent.iterdir():  # whatever the task names beside it
        if other.is_file():
            shutil.copy(other, folder / other.name)
    target = folder / example.name
    original = tomllib.loads(example.read_text(encoding="utf-8"))
    assert isinstance(load_task(example), Task)  # the unmutated file loads

    @seed(12)
    @settings(
        max_examples=40,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(mutated(original))
    def run(doc: dict[str, Any]) -> None:
        target.write_text(dump(doc), encoding="utf-8")
        check_outcome(target)

    run()


def test_dump_round_trips_every_example():
    for example in TASK_FILES:
        doc = tomllib.loads(example.read_text(encoding="utf-8"))
        assert tomllib.loads(dump(doc)) == doc, example


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("stature = 1.75", "stature = " + "9" * 400),
        ("facing = 0.0", "facing = 1e308"),
        ('name = "table"', 'name = "ta\\u001b[2Jble"'),
    ],
)
def test_scene_command_names_the_field_and_exits_2(old, new, tmp_path, capsys):
    text = (EXAMPLES / "paper_table" / "task.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "task.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    assert main(["scene", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: ") and err.count("\n") == 1, err
    assert not RAW_CONTROL.search(err)
    assert not (tmp_path / "out" / "scene.png").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("old", "new"),
    [("facing = 0.0", "facing = 1e200"), ("position = [0.0, 0.0]", "position = [0.0]")],
)
def test_plan_command_refuses_mutated_example(old, new, tmp_path, capsys):
    text = (EXAMPLES / "paper_table" / "task.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "task.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    assert main(["plan", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: [agent]: ") and err.count("\n") == 1, err
