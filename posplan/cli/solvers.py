"""``posplan solvers``: the positioner backends this installation knows (paper §3.2: the
body positioner; DESIGN.md §7).

It lists every backend of :func:`posplan.solvers.registry.solver_infos`, built-in or from the
``posplan.solvers`` entry-point group: its name, whether it can run here and, when it cannot,
why (a missing optional dependency, a plug-in that fails to import). ``--json`` prints the
same rows as a list of objects.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from posplan.cli.arguments import EXIT_OK, Subparsers, add_command, add_json_option

if TYPE_CHECKING:
    from posplan.solvers.registry import SolverInfo

HEADERS = ("name", "available", "description")


def add_solvers_command(sub: Subparsers) -> None:
    """Add ``solvers`` to the ``posplan`` command's subparsers."""
    help_text = "list the positioner backends, whether each can run here, and why not"
    p = add_command(sub, "solvers", help_text, cmd_solvers)
    add_json_option(p, "print the backends as JSON")


def solvers_json(rows: list[SolverInfo]) -> list[dict[str, object]]:
    return [
        {"name": r.name, "available": r.available, "description": r.description, "reason": r.reason}
        for r in rows
    ]


def solvers_table(rows: list[SolverInfo]) -> str:
    """An aligned table; an unavailable backend's reason follows its description."""
    cells = [
        (r.name, "yes" if r.available else "no", r.description if r.available else _unavailable(r))
        for r in rows
    ]
    widths = [max(len(c[k]) for c in [HEADERS, *cells]) for k in range(2)]
    lines = [f"{a:<{widths[0]}}  {b:<{widths[1]}}  {c}".rstrip() for a, b, c in [HEADERS, *cells]]
    return "\n".join(lines)


def _unavailable(row: SolverInfo) -> str:
    # A backend that failed to import has no description; the reason is all there is to say.
    if row.description:
        return f"{row.description} (unavailable: {row.reason})"
    return f"(unavailable: {row.reason})"


def cmd_solvers(args: argparse.Namespace) -> int:
    # Imported here: the backends pull in SciPy and the body model, which the other
    # commands' start-up should not pay for.
    from posplan.solvers.registry import solver_infos

    rows = solver_infos()
    if args.json:
        sys.stdout.write(json.dumps(solvers_json(rows), indent=1) + "\n")
    else:
        sys.stdout.write(solvers_table(rows) + "\n")
    return EXIT_OK
