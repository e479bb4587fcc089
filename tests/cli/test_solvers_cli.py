"""``posplan solvers``: the backends as an aligned table and as JSON."""

from __future__ import annotations

import json

import pytest

from posplan.cli.main import main
from posplan.solvers import registry
from posplan.solvers.backend import Positioner
from posplan.solvers.registry import solver_infos


class Offline(Positioner):
    key = "offline-ik"
    description = "a backend whose dependency is missing"

    @classmethod
    def unavailable(cls) -> str | None:
        return "needs the frobnicate library"

    def solve(self, problem):  # pragma: no cover - never instantiated
        raise AssertionError


@pytest.fixture
def offline():
    registry.reset()
    registry.register(Offline)
    yield
    registry.reset()


def test_text_lists_every_backend_in_aligned_columns(capsys):
    assert main(["solvers"]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    header, *lines = out.out.splitlines()
    assert header.split() == ["name", "available", "description"]
    names = [r.name for r in solver_infos()]
    assert [line.split()[0] for line in lines] == names
    rows = {line.split()[0]: line for line in lines}
    assert rows["scipy-ik"].split()[1] == "yes"
    assert "Zhao & Badler" in rows["scipy-ik"]
    # The columns line up: every row's availability and description start where the
    # header's do.
    column = header.index("available"), header.index("description")
    for line in lines:
        assert line[column[0] - 2 : column[0]] == "  " and line[column[0]] != " "
        assert line[column[1] - 2 : column[1]] == "  " and line[column[1]] != " "
    for row in solver_infos():
        if not row.available:
            assert rows[row.name].split()[1] == "no"
            assert f"(unavailable: {row.reason})" in rows[row.name]


def test_json_has_the_fields(capsys):
    assert main(["solvers", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data, list) and data
    for item in data:
        assert set(item) == {"name", "available", "description", "reason"}
        assert isinstance(item["available"], bool)
        assert (item["reason"] == "") == item["available"]
    by_name = {item["name"]: item for item in data}
    assert {"scipy-ik", "casadi-nlp"} <= set(by_name)
    assert by_name["scipy-ik"]["available"] is True
    assert "§3.3" in by_name["scipy-ik"]["description"]
    assert [item["name"] for item in data] == sorted(by_name)


def test_an_unavailable_backend_shows_no_and_its_reason(capsys, offline):
    assert main(["solvers"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("offline-ik"))
    assert line.split()[:2] == ["offline-ik", "no"]
    assert line.endswith(
        "a backend whose dependency is missing (unavailable: needs the frobnicate library)"
    )
    assert main(["solvers", "--json"]) == 0
    (item,) = [i for i in json.loads(capsys.readouterr().out) if i["name"] == "offline-ik"]
    assert item == {
        "name": "offline-ik",
        "available": False,
        "description": "a backend whose dependency is missing",
        "reason": "needs the frobnicate library",
    }
