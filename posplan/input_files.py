"""Reading the files a user hands posplan: rule files, task files, meshes, program JSON.

Nothing read from a file may exhaust the machine (DESIGN.md §11), so every such file goes
through :func:`read_bytes` or :func:`read_text`, which

- refuse anything that is not a regular file (``/dev/zero``, a FIFO, a folder), before it is
  opened for reading, so that a device cannot be read forever;
- refuse a file larger than its kind's cap, named in the message together with the
  environment variable that raises it (:data:`LIMITS`);
- read at most the cap plus one byte, so a file that grows while it is read is caught too.

:func:`check_inside` keeps the paths that one file names (an ``import``, a task file's
``rules`` and ``mesh``) inside the folders the user has allowed: the folder of the file
being read, the standard library, and the folders passed with ``--path``.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from posplan.errors import UsageError


@dataclass(frozen=True, slots=True)
class SizeLimit:
    """The largest file of one kind posplan reads [bytes], and the variable that raises it."""

    kind: str
    default_bytes: int
    variable: str

    def bytes(self) -> int:
        """The cap in force: the variable's value in MB if set and valid, else the default."""
        raw = os.environ.get(self.variable)
        if raw:
            try:
                megabytes = float(raw)
            except ValueError:
                raise UsageError(
                    f"{self.variable}={raw!r}: not a number; give the limit in megabytes"
                ) from None
            if not (megabytes > 0 and megabytes < 1e6):
                raise UsageError(
                    f"{self.variable}={raw!r}: give a limit of more than 0 and at most "
                    "1000000 megabytes"
                )
            return int(megabytes * 1_000_000)
        return self.default_bytes


#: The caps, by kind of file. Rule files of 10 MB hold about 170,000 facts; a 50 MB mesh
#: about a million faces in binary STL (meshes are simplified for collision anyway). A
#: program's JSON is about 14 times its rule text, so the program cap lets the compiled
#: form of a rule file near its own cap be read back.
LIMITS = {
    "rules": SizeLimit(".rules file", 16_000_000, "POSPLAN_MAX_RULES_MB"),
    "task": SizeLimit("task file", 1_000_000, "POSPLAN_MAX_TASK_MB"),
    "mesh": SizeLimit("mesh file", 64_000_000, "POSPLAN_MAX_MESH_MB"),
    "program": SizeLimit("program JSON file", 256_000_000, "POSPLAN_MAX_PROGRAM_MB"),
}


def _megabytes(n: int) -> str:
    return f"{n / 1_000_000:.1f} MB"


def check_regular_file(path: Path, what: str) -> os.stat_result:
    """The file's status, or a :class:`UsageError` when ``path`` is missing, a folder or
    not a regular file (a device, a FIFO, a socket): those are never opened.
    """
    try:
        status = path.stat()
    except FileNotFoundError:
        raise UsageError(f"{path}: no such file") from None
    except OSError as exc:
        raise UsageError(f"{path}: cannot be read: {exc.strerror}") from None
    if stat.S_ISDIR(status.st_mode):
        raise UsageError(f"{path}: is a folder, not a {what}")
    if not stat.S_ISREG(status.st_mode):
        raise UsageError(f"{path}: not a regular file; give the path of a {what}")
    return status


def read_bytes(path: str | Path, kind: str) -> bytes:
    """The content of a regular file of ``kind`` (a key of :data:`LIMITS`), within its cap."""
    limit = LIMITS[kind]
    path = Path(path)
    status = check_regular_file(path, limit.kind)
    cap = limit.bytes()
    too_big = (
        f"{path}: the {limit.kind} is larger than {_megabytes(cap)}; "
        f"set {limit.variable} (in MB) to raise the limit"
    )
    if status.st_size > cap:
        raise UsageError(too_big)
    try:
        with path.open("rb") as f:
            data = f.read(cap + 1)
    except OSError as exc:
        raise UsageError(f"{path}: cannot be read: {exc.strerror}") from None
    if len(data) > cap:
        raise UsageError(too_big)
    return data


def read_text(path: str | Path, kind: str) -> str:
    """The UTF-8 text of a regular file of ``kind``; a byte-order mark is dropped."""
    data = read_bytes(path, kind)
    try:
        # utf-8-sig: a byte-order mark, as some editors write, is not part of the text.
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise UsageError(f"{path}: not UTF-8 text (byte {exc.start})") from None


def is_inside(path: Path, roots: Iterable[Path]) -> bool:
    """Whether ``path``, links resolved, lies in one of ``roots`` (links resolved too)."""
    resolved = path.resolve()
    return any(resolved.is_relative_to(root.resolve()) for root in roots)


def check_inside(path: Path, roots: Iterable[Path], where: str) -> None:
    """A :class:`UsageError` naming ``where`` (``file:line:col`` or a task file's field)
    when ``path`` leaves every allowed root: an absolute path or one through ``..`` may
    only reach a folder the user passes with ``--path``.
    """
    roots = list(roots)
    if is_inside(path, roots):
        return
    raise UsageError(
        f"{where}: {path} is outside the task's folder and the search path; "
        f"pass its folder with --path {path.resolve().parent} to allow it"
    )
