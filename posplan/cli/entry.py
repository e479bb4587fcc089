"""The ``posplan`` console script: interruptions handled before anything heavy is imported.

The command line (:mod:`posplan.cli.main`) imports the compiler and Lark at start-up, and the
planning commands numpy, SciPy, trimesh and matplotlib: seconds during which Ctrl-C would
otherwise end in a ``KeyboardInterrupt`` traceback. :func:`main` first makes SIGTERM raise
:class:`Terminated` (SIGINT already raises ``KeyboardInterrupt``), and only then imports the
command line, so that from then on an interruption runs the ``finally`` blocks that remove
temporary files and prints one line: ``interrupted`` with exit 130 (128 + SIGINT), or
``terminated`` with exit 143 (128 + SIGTERM). This module and ``posplan/__init__.py`` import
nothing but the standard library, so the window before the handling is in place is the
interpreter's own start-up (DESIGN.md §11: no traceback).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence
from types import FrameType

__all__ = ["Terminated", "exit_code_of", "install_handlers", "main"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is so that it unwinds as for Ctrl-C.

    A subclass of ``KeyboardInterrupt`` so that code which lets Ctrl-C through (every
    ``except Exception``) lets this through too.
    """


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise Terminated


def install_handlers() -> None:
    """SIGINT raises ``KeyboardInterrupt``, SIGTERM raises :class:`Terminated`."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _raise_terminated)


def exit_code_of(exc: KeyboardInterrupt) -> int:
    """Print the one line for an interruption and return its exit code (130 or 143)."""
    if isinstance(exc, Terminated):
        line, code = "terminated", 128 + signal.SIGTERM
    else:
        line, code = "interrupted", 128 + signal.SIGINT
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # standard error closed: the exit code still says it
        pass
    return code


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
        _ignore_signals()
        return exit_code_of(exc)
    finally:
        # The command is over: a signal during the interpreter's shutdown changes nothing.
        _ignore_signals()


def _ignore_signals() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


if __name__ == "__main__":
    sys.exit(main())
