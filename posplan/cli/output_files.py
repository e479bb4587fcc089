"""Files that ``posplan compile`` and ``posplan fmt`` write: all of them or none (DESIGN.md §10).

Each file goes through a temporary file beside it, and every temporary file is renamed only
once all are written, so a failure (a full disk, a missing folder) leaves no output behind.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from posplan.errors import UsageError


def _mode_for(path: Path) -> int:
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_atomically(*outputs: tuple[Path, str]) -> None:
    """Write each ``(path, text)`` through a temporary file beside it, renaming only once
    every file is written, so that a failure leaves no output behind (DESIGN.md §10).
    """
    temps: list[tuple[str, Path]] = []
    try:
        for path, text in outputs:
            if path.is_symlink():  # rewrite the file the link points to, keep the link
                path = path.resolve()
            folder = path.parent if str(path.parent) else Path(".")
            if path.is_dir():
                raise UsageError(f"{path}: is a folder; name a file to write")
            if not folder.is_dir():
                raise UsageError(f"{path}: the folder {folder} does not exist")
            try:
                fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
                temps.append((tmp, path))
                with os.fdopen(fd, "w", encoding="utf-8") as f:
                    f.write(text)
                # mkstemp makes the file private; give it the mode a new file would get.
                os.chmod(tmp, _mode_for(path))
            except OSError as exc:
                raise UsageError(f"{path}: cannot be written: {exc.strerror}") from None
        for tmp, path in temps:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise UsageError(f"{path}: cannot be written: {exc.strerror}") from None
        temps.clear()
    finally:
        for tmp, _ in temps:
            Path(tmp).unlink(missing_ok=True)
