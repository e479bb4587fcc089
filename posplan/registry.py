"""A registry of named plug-ins that also reads a Python entry-point group.

Used for the relations and constraints that rules query (``posplan.plugins``) and, later,
for solver backends. Entry points are discovered lazily on first look-up; a name registered
twice is rejected; :meth:`Registry.reset` restores the built-in state for tests.
"""

from __future__ import annotations

from collections.abc import Iterator
from importlib.metadata import entry_points
from typing import Generic, TypeVar

from posplan.errors import PosplanError

T = TypeVar("T")


class DuplicatePluginError(PosplanError):
    """Two plug-ins claim the same name."""


class Registry(Generic[T]):
    """Named entries of type ``T``; ``group`` is the entry-point group read on first use.

    An entry point must load to an object accepted by ``register`` (for the plug-in
    registry, a :class:`~posplan.plugins.PluginSpec` or a list of them).
    """

    def __init__(self, group: str) -> None:
        self.group = group
        self._entries: dict[str, T] = {}
        self._builtin: dict[str, T] = {}
        self._discovered = False
        self.broken: dict[str, str] = {}

    def register(self, name: str, entry: T, *, builtin: bool = False) -> T:
        if name in self._entries and self._entries[name] is not entry:
            raise DuplicatePluginError(f"a plug-in named `{name}` is already registered")
        self._entries[name] = entry
        if builtin:
            self._builtin[name] = entry
        return entry

    def _discover(self) -> None:
        if self._discovered:
            return
        self._discovered = True
        for ep in entry_points(group=self.group):
            try:
                loaded = ep.load()
            except Exception as exc:  # a broken third-party plug-in must not stop posplan
                self.broken[ep.name] = f"{type(exc).__name__}: {exc}"
                continue
            items = loaded if isinstance(loaded, (list, tuple)) else [loaded]
            for item in items:
                self.register(getattr(item, "key", ep.name), item)

    def get(self, name: str) -> T | None:
        self._discover()
        return self._entries.get(name)

    def __contains__(self, name: object) -> bool:
        self._discover()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        self._discover()
        return iter(sorted(self._entries))

    def items(self) -> list[tuple[str, T]]:
        self._discover()
        return sorted(self._entries.items())

    def reset(self) -> None:
        """Forget everything but the built-in entries (for tests)."""
        self._entries = dict(self._builtin)
        self._discovered = False
        self.broken = {}
