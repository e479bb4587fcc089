"""Ctrl-C and SIGTERM as exceptions, and the one line and exit code each ends with
(DESIGN.md §11: no traceback; exit 130 for SIGINT, 143 for SIGTERM).

Imports nothing but the standard library: :mod:`posplan.cli.entry` installs these handlers
before anything heavy is imported.
"""

from __future__ import annotations

import signal
import sys
from types import FrameType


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


def ignore_signals() -> None:
    """Ignore both signals: the command is over, or its last line is being printed."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
