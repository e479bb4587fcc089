"""What ``posplan scene``, ``plan``, ``demo`` and ``explain`` share before they plan or draw:
the task file named on the command line, loaded once the same way for all four (DESIGN.md
§9), and the libraries kept quiet for ``--quiet``.

Both import numpy and the world only when called: the other commands' start-up should not
pay for them.
"""

from __future__ import annotations

import argparse
import logging
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from posplan.world.task import Task

__all__ = ["load", "quiet_libraries"]


def load(task_path: str, args: argparse.Namespace) -> Task:
    """The task of ``task_path``, its files allowed from the ``--path`` folders too, and
    no object inside the floor (so that ``scene`` refuses what ``plan`` would).
    """
    from posplan.pipeline.task_goal import check_above_floor
    from posplan.pipeline.task_loading import load_task

    task = load_task(task_path, search_path=args.path)
    check_above_floor(task)
    return task


@contextmanager
def quiet_libraries(quiet: bool) -> Iterator[None]:
    """With ``quiet``, the libraries say nothing for the block: Python's warnings (numpy's,
    matplotlib's, SciPy's), numpy's floating-point messages, and the warnings that
    matplotlib and trimesh log (which logging would print to standard error).
    """
    if not quiet:
        yield
        return
    import numpy as np

    was_disabled = logging.root.manager.disable
    logging.disable(logging.WARNING)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            yield
    finally:
        logging.disable(was_disabled)
