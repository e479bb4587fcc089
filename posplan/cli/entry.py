"""The ``posplan`` console script: interruptions handled before anything heavy is imported.

The command line (:mod:`posplan.cli.main`) imports the compiler and Lark at start-up, and the
planning commands numpy, SciPy, trimesh and matplotlib: seconds during which Ctrl-C would
otherwise end in a ``KeyboardInterrupt`` traceback. :func:`main` first makes SIGTERM raise
:class:`~posplan.cli.interrupts.Terminated` (SIGINT already raises ``KeyboardInterrupt``),
and only then imports the command line, so that from then on an interruption runs the
``finally`` blocks that remove temporary files and prints one line: ``interrupted`` with exit
130 (128 + SIGINT), or ``terminated`` with exit 143 (128 + SIGTERM). This module,
:mod:`posplan.cli.interrupts` and ``posplan/__init__.py`` import nothing but the standard
library, so the window before the handling is in place is the interpreter's own start-up
(DESIGN.md §11: no traceback).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from posplan.cli.interrupts import exit_code_of, ignore_signals, install_handlers

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``posplan`` command with ``argv`` (default: ``sys.argv[1:]``)."""
    install_handlers()
    try:
        from posplan.cli.main import main as cli_main

        code = cli_main(argv)
        # Flushed here, where an interruption is still caught, not at the interpreter's exit.
        sys.stdout.flush()
        sys.stderr.flush()
        return code
    except KeyboardInterrupt as exc:
        # A second signal while the line is printed must not turn into a traceback.
        ignore_signals()
        return exit_code_of(exc)
    finally:
        # The command is over: a signal during the interpreter's shutdown changes nothing.
        ignore_signals()


if __name__ == "__main__":
    sys.exit(main())
