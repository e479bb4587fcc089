"""Ctrl-C and SIGTERM as exceptions, and the one line and exit code each ends with
(DESIGN.md §11: no traceback; exit 130 for SIGINT, 143 for SIGTERM).

Imports nothing but the standard library: :mod:`posplan.cli.entry` installs these handlers
before anything heavy is imported.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from types import FrameType


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is so that it unwinds as for Ctrl-C.

    A subclass of ``KeyboardInterrupt`` so that code which lets Ctrl-C through (every
    ``except Exception``) lets this through too.
    """


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise Terminated


def install_handlers() -> None:
    """SIGINT raises ``KeyboardInterrupt``, SIGTERM raises :class:`Terminated`; one raised
    where Python cannot let it through (a finaliser) is delivered again (:func:`_redeliver`).
    """
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _raise_terminated)
    if sys.unraisablehook is not _redeliver:
        global _next_hook
        _next_hook = sys.unraisablehook
        sys.unraisablehook = _redeliver


_next_hook = sys.unraisablehook
#: How long [s] after a finaliser dropped an interruption it is sent again: long enough for
#: the program to be out of the finaliser (and its hook) even on a loaded machine.
REDELIVERY_DELAY = 0.05


def _redeliver(unraisable: object) -> None:
    """The hook for exceptions Python has to drop (raised in ``__del__``, as when a signal
    arrives while a library's object is finalised): an interruption is sent again, so that
    its handler raises it in the program's own code; anything else goes to the hook before.
    """
    exc = getattr(unraisable, "exc_value", None)
    if isinstance(exc, KeyboardInterrupt):
        signum = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
        # Sent from another thread, a moment later: raised now, here, it would be dropped
        # again; the main thread takes it at its next instruction out of the finaliser (and
        # should that be another finaliser, this hook sends it once more).
        threading.Timer(REDELIVERY_DELAY, os.kill, (os.getpid(), signum)).start()
        return
    _next_hook(unraisable)  # type: ignore[arg-type]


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


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while the block runs, then raise the first one received.

    For code that catches ``BaseException`` and would swallow the interruption: trimesh
    wraps every optional import that way, so Ctrl-C during its import would leave a broken
    module and a ``TypeError`` traceback instead of ``interrupted``.
    """
    received: list[int] = []

    def record(signum: int, frame: FrameType | None) -> None:
        received.append(signum)

    previous = {sig: signal.signal(sig, record) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if received:
            raise Terminated if received[0] == signal.SIGTERM else KeyboardInterrupt


def import_uninterrupted(modules: Sequence[str]) -> None:
    """Import ``modules`` with the signals deferred (:func:`signals_deferred`), so that an
    interruption during their import ends the command cleanly once they are whole.
    """
    with signals_deferred():
        for name in modules:
            importlib.import_module(name)
