"""Caching by content hash, so that a command's start-up does not parse unchanged rule files
again, nor compile an unchanged program again (the standard library above all).

Two kinds of entry, both pickles written atomically (a temporary file, then a rename):

- ``<key>.ast``: the :class:`~posplan.dsl.ast.RuleFile` of one file; the key is the SHA-256 of
  the cache format, posplan's version, the grammar, the file's name and its text.
- ``<key>.program``: the linked :class:`~posplan.compiler.program.Program` of a set of files
  and its warnings; the key hashes every file's key in load order and the plug-ins
  registered in Python (they are part of the symbol table). Only programs without errors
  are stored: errors are reported afresh each time.

The cache lives in ``$POSPLAN_CACHE_DIR``, else ``$XDG_CACHE_HOME/posplan``, else
``~/.cache/posplan``; ``POSPLAN_NO_CACHE=1`` turns it off. An entry that cannot be read (a
corrupt or truncated file, a pickle from another version) is ignored and written again; a
cache that cannot be written is simply not used.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import pickle
import tempfile
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from posplan.dsl import ast
from posplan.dsl.parser import parse_source
from posplan.dsl.source import Source
from posplan.errors import Diagnostic

_FORMAT = "posplan-cache-2"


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


def _read(entry: Path, check: Any) -> Any | None:
    """The object pickled in ``entry`` if there is one and ``check`` accepts it."""
    try:
        with entry.open("rb") as f:
            value = pickle.load(f)
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 - any unreadable entry is a miss, then rewritten
        return None
    return value if check(value) else None


def _write(folder: Path, entry: Path, value: Any) -> None:
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=entry.stem[:16], suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, entry)
        tmp = None
    except (OSError, pickle.PicklingError, TypeError, AttributeError, RecursionError):
        pass  # a value that cannot be stored (a very deep term, say) is simply not cached
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def cached_parse(source: Source) -> ast.RuleFile:
    """:func:`~posplan.dsl.parser.parse_source`, through the on-disk cache when there is one.

    Only files that parse are cached; a syntax error is reported afresh each time.
    """
    folder = cache_dir()
    if folder is None:
        return parse_source(source)
    entry = folder / f"{content_key(source)}.ast"
    tree = _read(entry, lambda v: isinstance(v, ast.RuleFile) and v.path == source.path)
    if tree is not None:
        return tree
    tree = parse_source(source)
    _write(folder, entry, tree)
    return tree


def load_program(sources: Sequence[Source]) -> tuple[Any, tuple[Diagnostic, ...]] | None:
    """The cached ``(program, warnings)`` of linking ``sources`` (in load order), or None."""
    from posplan.compiler.program import Program

    folder = cache_dir()
    if folder is None:
        return None

    def check(value: Any) -> bool:
        return (
            isinstance(value, tuple)
            and len(value) == 2
            and isinstance(value[0], Program)
            and isinstance(value[1], tuple)
            and all(isinstance(d, Diagnostic) for d in value[1])
        )

    return _read(folder / f"{program_key(sources)}.program", check)


def store_program(sources: Sequence[Source], program: Any, warnings: Sequence[Diagnostic]) -> None:
    """Cache the program linked from ``sources`` with the warnings linking gave."""
    folder = cache_dir()
    if folder is None or program is None:
        return
    _write(folder, folder / f"{program_key(sources)}.program", (program, tuple(warnings)))
