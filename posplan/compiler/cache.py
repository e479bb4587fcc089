"""Caching by content hash, so that a command's start-up does not parse unchanged rule files
again, nor compile an unchanged program again (the standard library above all).

Anyone who can write to the cache folder could otherwise decide what every posplan command
runs, so entries are plain JSON, never pickles: nothing read from the cache can run code.
Two kinds of entry, both written atomically (a temporary file, then a rename):

- ``<key>.ast.json``: the :class:`~posplan.dsl.ast.RuleFile` of one file as plain data
  (:mod:`posplan.compiler.ast_json`); the key is the SHA-256 of the cache format, posplan's
  version and code, the grammar, the file's name and its text.
- ``<key>.program.json``: the linked :class:`~posplan.compiler.program.Program` of a set of
  files, as its own JSON (DESIGN.md §5), and its warnings; the key hashes every file's key in
  load order and the plug-ins registered in Python (they are part of the symbol table). Only
  programs without errors are stored: errors are reported afresh each time. On the way back
  the program goes through the same checks as a program file from anyone
  (:mod:`posplan.compiler.program_schema`).

Files and programs of more than :data:`CACHED_TEXT_LIMIT` characters are not cached: for
them the cache would be slower than compiling.

The cache lives in ``$POSPLAN_CACHE_DIR``, else ``$XDG_CACHE_HOME/posplan``, else
``~/.cache/posplan``; ``POSPLAN_NO_CACHE=1`` turns it off. posplan creates the folder with
mode 0o700. A folder that is not the user's own, or that others may write to, is not used at
all; an entry that is not a regular file of the user's that only the user may write, or that
cannot be read or fails its checks (corrupt, truncated, of another version), is ignored and
written again; a cache that cannot be written is simply not used.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import stat
import tempfile
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from posplan.compiler.ast_json import BadEntry, rule_file_from_json, rule_file_to_json
from posplan.compiler.json_io import program_from_json, program_to_json
from posplan.dsl import ast
from posplan.dsl.parser import parse_source
from posplan.dsl.source import Source
from posplan.errors import Diagnostic, PosplanError

if TYPE_CHECKING:
    from posplan.compiler.program import Program

_FORMAT = "posplan-cache-3"
#: No entry posplan writes comes near this; a larger file is not read.
_MAX_ENTRY_BYTES = 512_000_000


def cache_dir() -> Path | None:
    """The cache folder, or None when ``POSPLAN_NO_CACHE`` is set."""
    if os.environ.get("POSPLAN_NO_CACHE"):
        return None
    explicit = os.environ.get("POSPLAN_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "posplan"


@functools.cache
def _salt() -> bytes:
    """What every key depends on besides the text: the format, posplan's version, and its
    own code and grammar, so that a changed posplan never reads an entry of an older one.
    """
    from posplan import __version__

    h = hashlib.sha256(_FORMAT.encode() + __version__.encode())
    package = Path(str(resources.files("posplan")))
    for path in sorted(package.rglob("*")):
        if path.suffix in (".py", ".lark"):
            h.update(str(path.relative_to(package)).encode() + b"\0" + path.read_bytes())
    return h.digest()


def content_key(source: Source) -> str:
    """The key of one file's parse: its name and text, under the grammar and version."""
    h = hashlib.sha256(_salt())
    h.update(source.path.encode())
    h.update(b"\0")
    h.update(source.text.encode())
    return h.hexdigest()


def program_key(sources: Sequence[Source]) -> str:
    """The key of a linked program: every file in load order, and the Python plug-ins."""
    from posplan.plugins import plugins

    h = hashlib.sha256(_salt())
    h.update(b"program\0")
    for key, spec in sorted(plugins.items()):
        h.update(repr((key, spec.kind, spec.name, spec.params)).encode())
        h.update(b"\0")
    h.update(b"files\0")
    for source in sources:
        h.update(content_key(source).encode())
    return h.hexdigest()


def _own_and_private(status: os.stat_result) -> bool:
    """Whether a file or folder is the user's own and nobody else may write to it."""
    getuid = getattr(os, "getuid", None)
    if getuid is not None and status.st_uid != getuid():
        return False
    return not status.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def usable_dir() -> Path | None:
    """The cache folder if it may be used: created (mode 0o700) when missing, and then
    used only if it is a folder of the user's own that others cannot write to.
    """
    folder = cache_dir()
    if folder is None:
        return None
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        status = folder.stat()
    except OSError:
        return None
    if not stat.S_ISDIR(status.st_mode) or not _own_and_private(status):
        return None
    return folder


def _read(entry: Path, load: Callable[[Any], Any]) -> Any | None:
    """What ``load`` makes of the JSON in ``entry``, or None: when there is no entry, when
    it is not a regular file of the user's that only the user may write (a link is not
    followed), or when it cannot be read or ``load`` refuses it.
    """
    try:
        # O_NONBLOCK: a FIFO planted under an entry's name must not hang the command.
        flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
        fd = os.open(entry, flags)
    except OSError:
        return None
    try:
        with os.fdopen(fd, "rb") as f:
            status = os.fstat(f.fileno())
            if not stat.S_ISREG(status.st_mode) or not _own_and_private(status):
                return None
            if status.st_size > _MAX_ENTRY_BYTES:
                return None
            document = json.loads(f.read(_MAX_ENTRY_BYTES + 1))
        if not isinstance(document, dict) or document.get("format") != _FORMAT:
            return None
        return load(document)
    except (OSError, ValueError, OverflowError, RecursionError, PosplanError):
        # Unreadable, not JSON, nested too deep, or failing its checks: a miss, rewritten.
        return None


def _write(folder: Path, entry: Path, make: Callable[[], dict[str, Any]]) -> None:
    tmp = None
    try:
        document = {"format": _FORMAT, **make()}
        text = json.dumps(document, ensure_ascii=False, allow_nan=False, separators=(",", ":"))
        # mkstemp makes the file 0o600: only its owner may read or write it.
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=entry.name[:16], suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, entry)
        tmp = None
    except (OSError, ValueError, TypeError, RecursionError):
        pass  # a value that cannot be stored (a very deep term, say) is simply not cached
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


#: The most text [characters] a cache entry is kept for. Past it, reading and checking the
#: entry's JSON costs more than parsing and compiling afresh (a 10 MB file of facts: 13 s
#: warm against 7 s cold, benchmarks/facts.py), and the entry would double the disk used.
CACHED_TEXT_LIMIT = 1_000_000


def _worth_caching(sources: Sequence[Source]) -> bool:
    return sum(len(s.text) for s in sources) <= CACHED_TEXT_LIMIT


def cached_parse(source: Source) -> ast.RuleFile:
    """:func:`~posplan.dsl.parser.parse_source`, through the on-disk cache when there is one.

    Only files that parse are cached; a syntax error is reported afresh each time.
    """
    folder = usable_dir()
    if folder is None or len(source.text) > CACHED_TEXT_LIMIT:
        return parse_source(source)
    entry = folder / f"{content_key(source)}.ast.json"

    def load(document: dict[str, Any]) -> ast.RuleFile | None:
        tree = rule_file_from_json(document.get("tree"))
        return tree if tree.path == source.path else None

    tree = _read(entry, load)
    if tree is not None:
        return tree
    tree = parse_source(source)
    _write(folder, entry, lambda: {"tree": rule_file_to_json(tree)})
    return tree


def load_program(sources: Sequence[Source]) -> tuple[Program, tuple[Diagnostic, ...]] | None:
    """The cached ``(program, warnings)`` of linking ``sources`` (in load order), or None."""
    folder = usable_dir()
    if folder is None or not _worth_caching(sources):
        return None
    entry = folder / f"{program_key(sources)}.program.json"

    def load(document: dict[str, Any]) -> tuple[Program, tuple[Diagnostic, ...]]:
        program = program_from_json(document.get("program"), str(entry))
        warnings = document.get("warnings")
        if not isinstance(warnings, list):
            raise BadEntry("warnings must be an array")
        return program, tuple(_diagnostic(d) for d in warnings)

    return _read(entry, load)


def store_program(
    sources: Sequence[Source], program: Program | None, warnings: Sequence[Diagnostic]
) -> None:
    """Cache the program linked from ``sources`` with the warnings linking gave."""
    folder = usable_dir()
    if folder is None or program is None or not _worth_caching(sources):
        return
    entry = folder / f"{program_key(sources)}.program.json"
    _write(
        folder,
        entry,
        lambda: {
            "program": program_to_json(program),
            "warnings": [_diagnostic_json(d) for d in warnings],
        },
    )


_DIAGNOSTIC_FIELDS = (
    "severity",
    "code",
    "message",
    "path",
    "line",
    "column",
    "width",
    "source_line",
    "hint",
    "notes",
)


def _diagnostic_json(d: Diagnostic) -> list[Any]:
    return [*(getattr(d, f) for f in _DIAGNOSTIC_FIELDS[:-1]), list(d.notes)]


def _diagnostic(value: Any) -> Diagnostic:
    """A warning as :func:`_diagnostic_json` wrote it; :class:`BadEntry` otherwise."""
    if not isinstance(value, list) or len(value) != len(_DIAGNOSTIC_FIELDS):
        raise BadEntry("a warning has ten fields")
    *texts, line, column, width, source_line, hint, notes = value
    ints = (line, column, width)
    if (
        not all(isinstance(t, str) for t in (*texts, source_line))
        or not all(type(n) is int and n >= 0 for n in ints)
        or not (hint is None or isinstance(hint, str))
        or not (isinstance(notes, list) and all(isinstance(n, str) for n in notes))
    ):
        raise BadEntry("a warning's fields have the wrong types")
    return Diagnostic(*texts, *ints, source_line, hint, tuple(notes))
