"""A task file loaded for planning: its solver checked against the installed backends
(posplan/pipeline/task_loading.py), through the API and the command line alike."""

from __future__ import annotations

import pytest
from helpers.tasks import paper_with, write_task

import posplan
from posplan.cli.main import main
from posplan.solvers.registry import solver_infos
from posplan.world.validation import TaskError

MISSPELT = paper_with('rules = ["paper_table.rules"]', 'solver = "scipy_ik"')


def test_the_public_loader_refuses_a_solver_this_installation_does_not_have(tmp_path):
    path = write_task(tmp_path, MISSPELT)
    with pytest.raises(TaskError) as info:
        posplan.load_task(path)
    assert (info.value.entry, info.value.field) == ("[task]", "solver")
    installed = ", ".join(info.name for info in solver_infos())
    assert str(info.value).endswith(
        "unknown solver 'scipy_ik'; did you mean 'scipy-ik'? "
        f"(`posplan solvers` lists them: {installed})"
    )


def test_the_public_loader_reads_a_solver_that_is_installed(tmp_path):
    text = paper_with('rules = ["paper_table.rules"]', 'solver = "casadi-nlp"')
    assert posplan.load_task(write_task(tmp_path, text)).solver == "casadi-nlp"


@pytest.mark.parametrize("command", ["scene", "explain"])
def test_the_command_line_refuses_it_at_the_field_before_planning(tmp_path, capsys, command):
    path = write_task(tmp_path, MISSPELT)
    assert main([command, str(path)]) == 2
    err = capsys.readouterr().err
    assert "[task]: unknown solver 'scipy_ik'; did you mean 'scipy-ik'?" in err
    assert "Traceback" not in err
