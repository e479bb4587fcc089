"""The output folder of ``posplan plan`` and ``posplan demo``: files written all at once, and
only posplan's own files ever replaced or removed (DESIGN.md §10–11).

The folder keeps a manifest, ``.posplan-manifest.json`` (format ``posplan.manifest/1``):
the name and SHA-256 of each file posplan wrote there. The rules:

- A rerun removes a file of the earlier run only if the manifest lists it and its content
  is still what posplan wrote (same SHA-256). A file the user changed is kept (and said so);
  a file the manifest does not list is never touched, whatever its name.
- A name posplan is about to write must be free, or hold a file of posplan's that is
  unchanged: a folder, a link or a user's file in the way stops the run before anything is
  changed, with a message naming it. So nothing of the user's is ever overwritten.
- Files are written into a hidden staging folder *inside* the output folder (named
  ``.posplan-staging-`` and a random suffix) and renamed into place: renames within one
  filesystem, even when the output folder is a mount point. The staging folder is removed on every
  exit, including Ctrl-C and SIGTERM (:mod:`posplan.cli.entry` turns both into exceptions);
  an output folder this run created is removed again when nothing was put in it.
- The commit (the renames, the manifest, the removals) runs with SIGINT and SIGTERM held
  off, so an interruption leaves either the old files or the new ones. While it runs, the
  manifest lists both the old and the new content of a replaced file, so that even a crash
  (SIGKILL) leaves every file posplan wrote listed.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from posplan.errors import UsageError

__all__ = ["MANIFEST", "MANIFEST_FORMAT", "OutputFolder", "held_signals"]

#: The manifest's file name inside the output folder.
MANIFEST = ".posplan-manifest.json"
#: The value of the manifest's ``format`` field.
MANIFEST_FORMAT = "posplan.manifest/1"
#: The staging folder's name prefix inside the output folder.
STAGING_PREFIX = ".posplan-staging-"
#: The largest manifest read [bytes]; posplan's own are a few hundred bytes.
MANIFEST_MAX_BYTES = 1 << 20


@contextmanager
def held_signals() -> Iterator[None]:
    """SIGINT and SIGTERM held off for the block, then delivered (in the main thread).

    The handlers are swapped for ones that only note the signal: blocking the signal in
    this thread would not do, since the C handler may run in another thread (numpy's).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def note(signum: int, _frame: object) -> None:
        pending.append(signum)

    old = {s: signal.signal(s, note) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        for s in dict.fromkeys(pending):
            signal.raise_signal(s)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _plain_name(name: object) -> bool:
    """A file name with no folder part (a manifest may not point outside its folder)."""
    return (
        isinstance(name, str)
        and name not in ("", ".", "..")
        and not any(c in name for c in "/\\\0")
    )


class OutputFolder:
    """The folder ``path`` that a command writes its files into; ``option`` names it in
    messages (``--out``).
    """

    def __init__(self, path: Path, option: str = "--out") -> None:
        self.path = path
        self.option = option

    def _fail(self, what: str, fix: str) -> UsageError:
        return UsageError(f"{what}; {fix}")

    # The manifest.

    def manifest(self) -> list[tuple[str, str]]:
        """The manifest's entries ``(name, sha256)`` (none without a manifest); a name may
        come twice while a commit runs. A manifest that is not posplan's is an error.
        """
        path = self.path / MANIFEST
        try:
            info = path.lstat()
        except FileNotFoundError:
            return []
        except OSError as exc:
            raise UsageError(f"{path}: cannot be read: {exc.strerror}") from None
        fix = "delete it (posplan then treats every file there as yours)"
        if not path.is_file() or path.is_symlink() or info.st_size > MANIFEST_MAX_BYTES:
            raise self._fail(f"{path}: is not a posplan manifest", fix)
        try:
            doc = json.loads(path.read_bytes())
        except (OSError, ValueError) as exc:
            raise self._fail(f"{path}: is not a posplan manifest ({exc})", fix) from None
        if not isinstance(doc, dict):
            doc = {}
        files = doc.get("files")
        if doc.get("format") != MANIFEST_FORMAT or not isinstance(files, list):
            raise self._fail(f"{path}: is not a {MANIFEST_FORMAT} manifest", fix)
        entries = []
        for i, entry in enumerate(files):
            name = entry.get("name") if isinstance(entry, dict) else None
            digest = entry.get("sha256") if isinstance(entry, dict) else None
            if not _plain_name(name) or not isinstance(digest, str) or len(digest) != 64:
                raise self._fail(f"{path}: files[{i}]: not a file name and its SHA-256", fix)
            entries.append((name, digest))
        return entries

    def _write_manifest(self, staging: Path, entries: Iterable[tuple[str, str]]) -> None:
        doc = {
            "format": MANIFEST_FORMAT,
            "about": "the files posplan wrote here; a rerun replaces or removes only these, "
            "and only while unchanged",
            "files": [{"name": n, "sha256": h} for n, h in entries],
        }
        tmp = staging / MANIFEST
        tmp.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, self.path / MANIFEST)

    def _is_posplans(self, name: str, entries: list[tuple[str, str]]) -> bool:
        """Whether ``name`` holds, unchanged, a file posplan wrote (a regular file)."""
        path = self.path / name
        if path.is_symlink() or not path.is_file():
            return False
        digests = {h for n, h in entries if n == name}
        return bool(digests) and _sha256(path) in digests

    # Checks, staging, commit.

    def check(self, names: Iterable[str]) -> None:
        """Raise :class:`~posplan.errors.UsageError` unless ``names`` can be written: the
        folder (or its parent, when it is new) is a writable folder, and each name is free
        or holds an unchanged file of posplan's. Changes nothing.
        """
        out = self.path
        if out.is_symlink() and not out.is_dir() or out.exists() and not out.is_dir():
            raise UsageError(
                f"{out}: is not a folder; {self.option} names the folder to write into"
            )
        if not out.exists():
            parent = out.absolute().parent
            if not parent.is_dir():
                raise UsageError(f"{out}: its folder {parent} does not exist")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise UsageError(f"{out}: cannot be created: {parent} is not writable")
            return
        if not os.access(out, os.W_OK | os.X_OK):
            raise UsageError(f"{out}: is not writable; choose another {self.option}")
        entries = self.manifest()
        for name in names:
            path = out / name
            if not (path.exists() or path.is_symlink()):
                continue
            if path.is_dir() and not path.is_symlink():
                raise self._fail(
                    f"{path}: is a folder, in the way of posplan's {name}",
                    f"move it, or choose another {self.option}",
                )
            if not self._is_posplans(name, entries):
                raise self._fail(
                    f"{path}: is in the way: posplan did not write it, or it has changed "
                    f"since (it is not as {MANIFEST} lists it)",
                    f"move it away, or choose another {self.option}",
                )

    @contextmanager
    def staging(self) -> Iterator[Path]:
        """A fresh staging folder inside the output folder (created, with the output
        folder when new); on leaving, the staging folder is removed, and a new output
        folder too when it is still empty.
        """
        created = not self.path.exists()
        staging: Path | None = None
        try:
            if created:
                self.path.mkdir()
            staging = Path(tempfile.mkdtemp(dir=self.path, prefix=STAGING_PREFIX))
        except OSError as exc:
            raise UsageError(f"{self.path}: cannot be written: {exc.strerror}") from None
        try:
            yield staging
        finally:
            with held_signals():
                shutil.rmtree(staging, ignore_errors=True)
                if created:
                    try:
                        self.path.rmdir()  # only when empty: nothing was committed
                    except OSError:
                        pass

    def commit(self, staging: Path, names: list[str]) -> list[str]:
        """Move ``names`` from ``staging`` into the folder, remove the earlier run's files
        that this one does not write (unchanged ones only), and write the manifest. Returns
        the names of files kept because they changed since posplan wrote them.
        """
        with held_signals():
            self.check(names)  # again: the folder may have changed while the files were drawn
            old = self.manifest()
            new = [(name, _sha256(staging / name)) for name in names]
            try:
                self._write_manifest(staging, [*old, *new])  # both, until the moves are done
                for name in names:
                    os.replace(staging / name, self.path / name)
                kept = []
                written = set(names)
                for name in dict.fromkeys(n for n, _ in old):
                    if name in written or not (self.path / name).exists():
                        continue
                    if self._is_posplans(name, old):
                        (self.path / name).unlink()
                    else:
                        kept.append(name)
                self._write_manifest(staging, new)
            except OSError as exc:
                raise UsageError(f"{self.path}: cannot be written: {exc.strerror}") from None
        return kept
