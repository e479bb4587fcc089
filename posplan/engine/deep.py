"""Room for deep proofs: running the engine and the planner on a thread with a big stack.

Each nested call of a compiled predicate is a nested Python generator, and CPython resumes
nested generators on the C stack. The main thread's stack (8 MiB) holds some tens of
thousands of them; a thread started by :func:`run_deep` holds hundreds of thousands, so a
Horn program may recurse as deep as a Prolog program of the same size would without
crashing the interpreter. Elsewhere :func:`depth_allowed` caps the depth budget instead.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

#: Stack of a deep thread, in bytes (virtual memory: only pages touched are used).
DEEP_STACK_BYTES = 768 * 1024 * 1024
#: The deepest nesting allowed on a deep thread, and on any other thread.
DEEP_LIMIT = 400_000
SHALLOW_LIMIT = 8_000

_local = threading.local()


def in_deep_thread() -> bool:
    return getattr(_local, "deep", False)


def depth_allowed(budget: int) -> int:
    """The depth budget this thread can honour without overflowing its C stack, with
    Python's recursion limit raised to match (it counts generator frames too).
    """
    depth = min(budget, DEEP_LIMIT if in_deep_thread() else SHALLOW_LIMIT)
    wanted = depth + 1_000 + _frames_below()
    if sys.getrecursionlimit() < wanted:
        sys.setrecursionlimit(wanted)
    return depth


def _frames_below() -> int:
    n, frame = 0, sys._getframe()
    while frame is not None:
        n += 1
        frame = frame.f_back
    return n


def run_deep(fn: Callable[[], T]) -> T:
    """``fn()`` on a thread with a big stack; its result returned or its exception raised
    here. Ctrl-C in the calling thread still interrupts: the worker is a daemon.
    """
    outcome: dict[str, object] = {}

    def work() -> None:
        _local.deep = True
        try:
            outcome["value"] = fn()
        except BaseException as exc:  # handed to the caller, re-raised there
            outcome["error"] = exc

    old = threading.stack_size()
    threading.stack_size(DEEP_STACK_BYTES)
    try:
        worker = threading.Thread(target=work, name="posplan-deep", daemon=True)
        worker.start()
    finally:
        threading.stack_size(old)
    while worker.is_alive():
        worker.join(0.2)
    if "error" in outcome:
        raise outcome["error"]  # type: ignore[misc]
    return outcome["value"]  # type: ignore[return-value]
