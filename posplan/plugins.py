"""Plug-ins: relations, constraints and functions implemented in Python (paper §2.3,
Table 5), and the registry of named plug-ins that the solver backends use too.

A ``.rules`` file can never run code: whatever it queries or constrains that no rule defines
is a plug-in. A plug-in is known to the compiler by its :class:`PluginSpec` (name, parameter
types, kind), registered here or through the entry-point group ``posplan.plugins``, so that
rule files can use it without declaring it. The implementations (the world's spatial
relations, the solvers' constraints) attach their callables to the same spec.

A :class:`Registry` discovers its entry-point group lazily on first look-up, rejects a name
registered twice, remembers a broken third-party plug-in with its reason, and
:meth:`Registry.reset` restores the built-in state for tests.

May import: ``posplan.errors`` only; the compiler, the world and the solvers import it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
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


PLUGIN_KINDS = ("relation", "constraint", "function")

#: The parameter types the compiler knows; they let it spot swapped arguments.
PARAM_TYPES = (
    "agent",
    "part",
    "position",
    "vector",
    "direction",
    "object",
    "region",
    "chain",
    "pivot",
    "number",
    "time",
    "interval",
    "term",
)


@dataclass(frozen=True, slots=True)
class PluginSpec:
    """A plug-in's signature and, once one is attached, its implementation.

    ``params`` are ``(name, type)`` pairs, type one of :data:`PARAM_TYPES` or None; a name
    written ``-Position`` marks an output parameter, as in a rule file's declaration.
    """

    kind: str
    name: str
    params: tuple[tuple[str, str | None], ...]
    implementation: Callable[..., object] | None = None
    doc: str = ""

    @property
    def key(self) -> str:
        return f"{self.name}/{len(self.params)}"


plugins: Registry[PluginSpec] = Registry("posplan.plugins")


def register_plugin(spec: PluginSpec) -> PluginSpec:
    """Make ``spec`` known to the compiler (and, with an implementation, to the planner)."""
    if spec.kind not in PLUGIN_KINDS:
        raise ValueError(f"plug-in kind must be one of {PLUGIN_KINDS}, not {spec.kind!r}")
    return plugins.register(spec.key, spec)
