"""The positioner registry: built-in backends, third-party ones from entry points, and the
reasons a backend cannot run (DESIGN.md §7).
"""

from __future__ import annotations

import importlib
import sys
import textwrap
from pathlib import Path

import pytest

from posplan.body.model import build_body
from posplan.plugins import DuplicatePluginError
from posplan.solvers import registry
from posplan.solvers.backend import Positioner
from posplan.solvers.goals import PointGoal
from posplan.solvers.problem import placement_problem
from posplan.solvers.registry import UnknownSolverError, positioner, solver_infos
from posplan.solvers.scipy_ik import ScipyIK

FAKE_MODULE = '''
"""A third-party backend: answers with the seed posture, judged like every other."""

from posplan.solvers.backend import Positioner
from posplan.solvers.problem import placement_problem
from posplan.solvers.goals import PointGoal
from posplan.solvers.placement import judge


class FakeIK(Positioner):
    key = "fake-ik"
    description = "returns the seed posture"

    def __init__(self, note="none"):
        self.note = note

    def solve(self, problem):
        return judge(problem, problem.seed, "fake-ik")


def not_a_solver():
    return None
'''

ENTRY_POINTS = """
[posplan.solvers]
fake-ik = fakeik_pkg:FakeIK
broken-ik = no_such_module:X
odd-ik = fakeik_pkg:not_a_solver
"""


@pytest.fixture(autouse=True)
def clean_registry():
    registry.reset()
    yield
    registry.reset()
    sys.modules.pop("fakeik_pkg", None)
    importlib.invalidate_caches()


def infos() -> dict[str, registry.SolverInfo]:
    return {row.name: row for row in solver_infos()}


@pytest.fixture
def fake_distribution(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A real distribution ``fakeik 0.1`` on ``sys.path``: a package and its dist-info."""
    package = tmp_path / "fakeik_pkg"
    package.mkdir()
    (package / "__init__.py").write_text(FAKE_MODULE, encoding="utf-8")
    info = tmp_path / "fakeik-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: fakeik\nVersion: 0.1\n", encoding="utf-8"
    )
    (info / "entry_points.txt").write_text(textwrap.dedent(ENTRY_POINTS), encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    registry.reset()  # so that the next look-up reads the entry points again
    return tmp_path


def test_builtins_are_listed_and_scipy_ik_runs():
    rows = infos()
    assert set(registry.BUILTIN) <= set(rows)
    scipy = rows["scipy-ik"]
    assert scipy.available and scipy.reason == ""
    assert "§3.3" in scipy.description
    solver = positioner("scipy-ik", restarts=0)
    assert isinstance(solver, ScipyIK) and solver.restarts == 0
    assert [r.name for r in solver_infos()] == sorted(rows)


def test_casadi_nlp_is_listed_and_runs_when_available():
    row = infos()["casadi-nlp"]
    if row.available:
        solver = positioner("casadi-nlp")
        assert isinstance(solver, Positioner) and solver.key == "casadi-nlp"
        assert row.description
    else:
        # Not importable (or missing its dependency): the listing says why, and asking
        # for it by name gives that reason rather than "unknown".
        assert row.reason
        with pytest.raises(UnknownSolverError, match="unavailable") as info:
            positioner("casadi-nlp")
        assert row.reason in str(info.value)


def test_unknown_name_lists_the_available_ones():
    with pytest.raises(UnknownSolverError) as info:
        positioner("nope")
    message = str(info.value)
    assert "'nope'" in message
    available = [r.name for r in solver_infos() if r.available]
    assert "scipy-ik" in available
    for name in available:
        assert name in message
    assert "`posplan solvers`" in message


def test_a_bad_option_is_refused_naming_the_solver():
    with pytest.raises(UnknownSolverError, match=r"solver 'scipy-ik':.*no_such_option"):
        positioner("scipy-ik", no_such_option=1)


def test_entry_point_backend_is_discovered_and_solves(fake_distribution):
    solver = positioner("fake-ik", note="hello")
    assert type(solver).__name__ == "FakeIK" and solver.note == "hello"
    assert type(solver).__module__ == "fakeik_pkg"
    row = infos()["fake-ik"]
    assert row.available and row.reason == ""
    assert row.description == "returns the seed posture"
    # The built-ins are still there beside it.
    assert infos()["scipy-ik"].available
    # Its answer goes through the common judge: the seed leaves the far hand goal unmet.
    body = build_body()
    problem = placement_problem(body, [PointGoal("right_hand", (0.4, -0.2, 1.0), "shoulder")])
    placement = solver.solve(problem)
    assert placement.backend == "fake-ik"
    assert placement.failed == ("right_hand",)
    assert placement.residuals["right_hand"] > 0.1
    assert placement.message.startswith("fake-ik: could not meet right_hand")


def test_broken_entry_point_is_listed_with_its_import_error(fake_distribution):
    row = infos()["broken-ik"]
    assert not row.available
    assert "ModuleNotFoundError" in row.reason and "no_such_module" in row.reason
    assert "broken-ik" not in [r.name for r in solver_infos() if r.available]
    with pytest.raises(UnknownSolverError, match="no_such_module"):
        positioner("broken-ik")


def test_entry_point_that_is_not_a_positioner_is_listed_as_unavailable(fake_distribution):
    row = infos()["odd-ik"]
    assert not row.available
    assert row.reason == "the entry point loads not_a_solver, not a Positioner subclass"
    with pytest.raises(UnknownSolverError, match="not a Positioner subclass"):
        positioner("odd-ik")
    assert infos()["fake-ik"].available  # one odd plug-in does not hide the others


def test_reset_forgets_entry_points_but_keeps_the_builtins(fake_distribution, monkeypatch):
    assert "fake-ik" in infos()
    monkeypatch.undo()  # the distribution leaves sys.path
    importlib.invalidate_caches()
    registry.reset()
    rows = infos()
    assert not {"fake-ik", "broken-ik", "odd-ik"} & set(rows)
    assert rows["scipy-ik"].available


class Unplugged(Positioner):
    key = "unplugged-ik"
    description = "needs a library this machine lacks"

    @classmethod
    def unavailable(cls) -> str | None:
        return "the frobnicate library is not installed"

    def solve(self, problem):  # pragma: no cover - never reached
        raise AssertionError("an unavailable backend must not be instantiated")


def test_unavailable_backend_is_listed_with_its_reason():
    registry.register(Unplugged)
    row = infos()["unplugged-ik"]
    assert not row.available
    assert row.reason == "the frobnicate library is not installed"
    assert row.description == Unplugged.description
    with pytest.raises(UnknownSolverError, match="frobnicate library is not installed"):
        positioner("unplugged-ik")
    with pytest.raises(UnknownSolverError) as info:
        positioner("nope")
    assert "unplugged-ik" not in str(info.value)  # only the available ones are offered


def test_a_second_backend_under_a_builtin_name_is_refused():
    class Impostor(ScipyIK):
        key = "scipy-ik"

    with pytest.raises(DuplicatePluginError, match="scipy-ik"):
        registry.register(Impostor)
    assert positioner("scipy-ik").__class__ is ScipyIK
    registry.register(ScipyIK)  # the same class again is harmless
