"""Positioner backends by name (DESIGN.md §7; STYLE.md habit 8).

The built-in backends register here; others come from the entry-point group
``posplan.solvers``, each entry point loading to a :class:`~posplan.solvers.backend.Positioner`
subclass whose ``key`` is its name. A backend whose module or dependency cannot load is listed
with the reason, so that ``posplan solvers`` can say why it is unavailable.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import import_module

from posplan.errors import PosplanError
from posplan.plugins import Registry
from posplan.solvers.backend import Positioner

#: The registry of positioner classes, read from ``posplan.solvers`` entry points as well.
solvers: Registry[type[Positioner]] = Registry("posplan.solvers")

#: Built-in backends: registry name → module that defines it.
BUILTIN = {"scipy-ik": "posplan.solvers.scipy_ik", "casadi-nlp": "posplan.solvers.casadi_nlp"}
_builtin_errors: dict[str, str] = {}


class UnknownSolverError(PosplanError):
    """A backend name that is not registered, or one that cannot run here."""


def _load_builtins() -> None:
    for name, module in BUILTIN.items():
        if name in solvers._builtin or name in _builtin_errors:
            continue
        try:
            import_module(module)
        except ImportError as exc:
            _builtin_errors[name] = f"cannot import {module}: {exc}"


def register(cls: type[Positioner], *, builtin: bool = False) -> type[Positioner]:
    """Register a backend class under ``cls.key``."""
    solvers.register(cls.key, cls, builtin=builtin)
    return cls


@dataclass(frozen=True)
class SolverInfo:
    """One row of ``posplan solvers``: a backend, whether it can run, and why not."""

    name: str
    description: str
    available: bool
    reason: str = ""


def solver_infos() -> list[SolverInfo]:
    """Every known backend, built-in or from entry points, with its availability."""
    _load_builtins()
    rows = []
    for name, cls in solvers.items():
        reason = _reason(cls)
        rows.append(SolverInfo(name, getattr(cls, "description", ""), reason is None, reason or ""))
    for name, reason in {**_builtin_errors, **solvers.broken}.items():
        rows.append(SolverInfo(name, "", False, reason))
    return sorted(rows, key=lambda r: r.name)


def _reason(cls: object) -> str | None:
    """Why ``cls`` cannot run: its own reason, or that an entry point loaded something else."""
    if not (isinstance(cls, type) and issubclass(cls, Positioner)):
        what = getattr(cls, "__qualname__", type(cls).__name__)
        return f"the entry point loads {what}, not a Positioner subclass"
    return cls.unavailable() or None  # an empty reason is no reason: the backend can run


def positioner(name: str, **options: object) -> Positioner:
    """An instance of backend ``name`` with ``options``; an unknown or unavailable name raises
    :class:`UnknownSolverError` listing what there is.
    """
    _load_builtins()
    cls = solvers.get(name)
    failed = {**_builtin_errors, **solvers.broken}.get(name)
    if cls is None and failed:  # known, but its module did not import: say why
        raise UnknownSolverError(f"solver {name!r} is unavailable here: {failed}")
    if cls is None:
        known = ", ".join(r.name for r in solver_infos() if r.available)
        raise UnknownSolverError(
            f"unknown solver {name!r}; available: {known} (`posplan solvers` lists them)"
        )
    reason = _reason(cls)
    if reason:
        raise UnknownSolverError(f"solver {name!r} is unavailable here: {reason}")
    try:
        return cls(**options)
    except TypeError as exc:
        raise UnknownSolverError(f"solver {name!r}: {exc}") from None


def reset() -> None:
    """Forget backends registered by tests (the built-ins stay)."""
    solvers.reset()
