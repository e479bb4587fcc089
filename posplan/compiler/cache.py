"""Caching parsed files by content hash, so that start-up does not parse unchanged rule
files again (the standard library above all).

The cache lives in ``$POSPLAN_CACHE_DIR``, else ``$XDG_CACHE_HOME/posplan``, else
``~/.cache/posplan``; ``POSPLAN_NO_CACHE=1`` turns it off. An entry is keyed by the SHA-256
of the text, the grammar and posplan's version, so any change to either misses. A cache that
cannot be read or written is simply not used.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import tempfile
from importlib import resources
from pathlib import Path

from posplan.dsl import ast
from posplan.dsl.parser import parse_source
from posplan.dsl.source import Source

_FORMAT = "posplan-ast-1"


def cache_dir() -> Path | None:
    if os.environ.get("POSPLAN_NO_CACHE"):
        return None
    explicit = os.environ.get("POSPLAN_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "posplan"


@functools.cache
def _salt() -> bytes:
    from posplan import __version__

    grammar = resources.files("posplan.dsl").joinpath("grammar.lark").read_bytes()
    return hashlib.sha256(_FORMAT.encode() + __version__.encode() + grammar).digest()


def content_key(source: Source) -> str:
    h = hashlib.sha256(_salt())
    h.update(source.path.encode())
    h.update(b"\0")
    h.update(source.text.encode())
    return h.hexdigest()


def cached_parse(source: Source) -> ast.RuleFile:
    """:func:`~posplan.dsl.parser.parse_source`, through the on-disk cache when there is one.

    Only files that parse are cached; a syntax error is reported afresh each time.
    """
    folder = cache_dir()
    if folder is None:
        return parse_source(source)
    entry = folder / f"{content_key(source)}.ast"
    try:
        with entry.open("rb") as f:
            tree = pickle.load(f)
        if isinstance(tree, ast.RuleFile):
            return tree
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, TypeError):
        pass
    tree = parse_source(source)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            pickle.dump(tree, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, entry)
    except OSError:
        pass
    return tree
