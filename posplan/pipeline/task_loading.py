"""A task file loaded for planning (DESIGN.md §9): the world's reader, told which
positioner backends this installation has, so that a ``[task] solver`` naming none of
them is refused at that field when the file is read, not later when it plans.

The world cannot ask the solvers itself (they are a later stage of the pipeline); this is
the one place that brings the two together, for ``posplan.load_task`` and the command line.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from posplan.solvers.registry import solver_infos
from posplan.world import taskfile
from posplan.world.task import Task

__all__ = ["load_task"]


def load_task(
    path: str | os.PathLike[str], *, search_path: Sequence[str | os.PathLike[str]] = ()
) -> Task:
    """The task of ``path``, read and checked as :func:`posplan.world.taskfile.load_task`
    reads it, with its solver checked against the installed backends; its ``rules`` and
    meshes may also come from the ``search_path`` folders (``--path``).
    """
    installed = [info.name for info in solver_infos()]
    return taskfile.load_task(path, search_path=search_path, solvers=installed)
