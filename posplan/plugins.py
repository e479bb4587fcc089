"""Relations, constraints and functions implemented in Python (paper §2.3, Table 5).

A ``.rules`` file can never run code: whatever it queries or constrains that no rule defines
is a plug-in. A plug-in is known to the compiler by its :class:`PluginSpec` (name, parameter
types, kind), registered here or through the entry-point group ``posplan.plugins``, so that
rule files can use it without declaring it. The implementations (the world's spatial
relations, the solvers' constraints) attach their callables to the same spec.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from posplan.registry import Registry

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
