"""Reading a task file's fields (DESIGN.md §9, §11; ``docs/task-file.md``).

:class:`FieldReader` reads typed values and fails with one
:class:`~posplan.world.validation.TaskError` naming the file, the entry and the field:
unknown names (with "did you mean"), types, finite numbers within their ranges
(:data:`COORDINATE` and :data:`SIZE` [m], :data:`ANGLE` [deg], :data:`SCALE`), vector
lengths, paths that must stay inside the allowed folders (:meth:`FieldReader.inside`), and
the mesh files (:meth:`FieldReader.mesh`, through :mod:`posplan.world.meshfile`).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from posplan.errors import did_you_mean
from posplan.world.validation import TaskError

if TYPE_CHECKING:
    from posplan.world.meshfile import MeshFile

#: Names of the agent, objects and parts are atoms of the rule language (grammar.lark ATOM).
NAME = re.compile(r"[a-z][A-Za-z0-9_]*(?:-[a-z][A-Za-z0-9_]*)*\Z")
#: The ranges of a task file's numbers: a coordinate [m] (the scene lies within 1 km of the
#: origin), a size [m] (1 mm to 100 m), an angle [deg], a mesh's scale factor.
COORDINATE = (-1000.0, 1000.0)
SIZE = (0.001, 100.0)
ANGLE = (-360.0, 360.0)
SCALE = (1e-4, 1e4)


class FieldReader:
    """Reads typed fields of the task file at ``path``; every ``fail`` names the file, the
    entry (``[agent]``, ``object 'table', part 'top'``) and the field.
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(
        self, entry: str | None, field: str | None, message: str, hint: str | None = None
    ) -> TaskError:
        return TaskError(self.path, message, entry=entry, field=field, hint=hint)

    def fields(
        self,
        raw: dict[str, Any],
        entry: str | None,
        known: tuple[str, ...],
        prefix: str = "",
        what: str = "field",
    ) -> None:
        """Every key of ``raw`` is one of ``known``; else "unknown field" with a guess."""
        for key in raw:
            if key not in known:
                listed = ", ".join(f"'{prefix}{k}'" for k in known)
                hint = did_you_mean(key, known, quote="'", prefix=prefix)
                guess = f"; {hint}" if hint else f"; expected one of {listed}"
                raise self.fail(entry, prefix + key, f"unknown {what} '{prefix}{key}'{guess}")

    def table(
        self, value: Any, entry: str | None, field: str | None, name: str, example: str = ""
    ) -> dict[str, Any]:
        if not isinstance(value, dict):
            such = f" such as {example}" if example else ""
            raise self.fail(entry, field, f"{name} must be a table{such}, got {show(value)}")
        return value

    def string(self, value: Any, entry: str | None, field: str) -> str:
        if not isinstance(value, str):
            raise self.fail(entry, field, f"{field} must be a string, got {show(value)}")
        return value

    def name(self, value: Any, entry: str | None, field: str = "name") -> str:
        text = self.string(value, entry, field)
        if not NAME.match(text):
            raise self.fail(
                entry,
                field,
                f"{field} {text!r} is not a name of the rule language:"
                " start with a lowercase letter, then letters, digits, '_' or "
                "single '-' between words",
            )
        return text

    def number(
        self,
        value: Any,
        entry: str | None,
        field: str,
        unit: str = "",
        *,
        positive: bool = False,
        finite: bool = True,
        within: tuple[float, float] | None = None,
    ) -> float:
        """A number (an integer or a float, not a Boolean), finite, > 0 if asked, and in
        ``within`` (bounds included) if given; an integer too large for a float fails too.
        """
        unit = f" {unit}" if unit else ""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(entry, field, f"{field} must be a number{unit}, got {show(value)}")
        try:
            number = float(value)
        except OverflowError:  # a 400-digit integer: no range takes it, finite or not
            number = math.nan
            finite = True
        if finite and not math.isfinite(number):
            raise self.fail(
                entry, field, f"{field} must be a finite number{unit}, got {show(value)}"
            )
        if positive and number <= 0:
            raise self.fail(entry, field, f"{field} must be positive, got {show(value)}")
        if within is not None and not within[0] <= number <= within[1]:
            lo, hi = within
            span = f"within ±{hi:g}" if lo == -hi else f"between {lo:g} and {hi:g}"
            unit = " " + unit.strip(" []") if unit else ""
            raise self.fail(entry, field, f"{field} must be {span}{unit}, got {show(value)}")
        return number

    def vector(
        self,
        value: Any,
        entry: str | None,
        field: str,
        n: int,
        unit: str = "",
        *,
        positive: bool = False,
        within: tuple[float, float] | None = None,
    ) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(
                entry,
                field,
                f"{field} must be a list of {n} numbers"
                f"{' ' + unit if unit else ''}, got {show(value)}",
            )
        return tuple(
            self.number(v, entry, f"{field}[{i}]", unit, positive=positive, within=within)
            for i, v in enumerate(value)
        )

    def inside(self, target: Path, roots: list[Path], entry: str, field: str, name: str) -> None:
        """``target`` (written ``name`` in ``field``) is a name the system takes and lies in
        one of ``roots``; else the message says which folder to pass with ``--path``.
        """
        import os

        from posplan.input_files import is_inside

        if "\x00" in name:
            raise self.fail(entry, field, f"{field} {show(name)} holds a NUL character")
        try:
            os.stat(target)
        except FileNotFoundError:
            pass  # the caller says so, with where it looked
        except OSError as exc:  # a name too long, a loop of links
            raise self.fail(entry, field, f"{field} {show(name)}: {exc.strerror}") from None
        if not is_inside(target, roots):
            folder = target.resolve().parent
            raise self.fail(
                entry,
                field,
                f"{field} {name!r} is outside the task's folder and "
                "the search path; pass its folder with --path "
                f"{folder} to allow it",
            )

    def mesh(
        self, name: str, entry: str, scale: tuple[float, float, float], roots: list[Path]
    ) -> MeshFile:
        """The mesh file ``name`` (relative to the task file, inside ``roots``) read, checked
        and scaled by :func:`posplan.world.meshfile.read_mesh`; a missing file, one outside
        the allowed folders, a format trimesh does not read and every problem the reader
        finds fail naming the part and the file.
        """
        import trimesh

        from posplan.world.meshfile import MeshFileError, read_mesh

        target = self.path.parent / name
        self.inside(target, roots, entry, "mesh", name)
        if not target.exists():
            raise self.fail(entry, "mesh", f"mesh file {name!r} not found (looked for {target})")
        if target.is_dir():
            raise self.fail(entry, "mesh", f"mesh file {name!r} is a folder (looked for {target})")
        formats = sorted(trimesh.available_formats())
        suffix = "".join(target.suffixes[-2:]) if target.name.endswith(".tar.gz") else target.suffix
        suffix = suffix.lower().lstrip(".")
        if suffix not in formats:
            raise self.fail(
                entry,
                "mesh",
                f"mesh {name!r}: trimesh reads no "
                f"'{target.suffix if suffix else ''}' files; it reads "
                f"{', '.join('.' + f for f in formats)}",
            )
        try:
            return read_mesh(target, name, scale, suffix)
        except MeshFileError as exc:
            raise self.fail(entry, "mesh", str(exc)) from exc.__cause__


def show(value: Any) -> str:
    """A value as a message shows it: TOML's spelling for Booleans, tables by kind, an
    integer of more than 20 digits by its length, long strings and lists cut short.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        shown = [show(v) for v in value[:8]] + (["..."] if len(value) > 8 else [])
        return "[" + ", ".join(shown) + "]"
    if isinstance(value, int) and abs(value) >= 10**20:
        digits = int(abs(value).bit_length() * math.log10(2)) + 1
        return f"an integer of about {digits} digits"
    if isinstance(value, str) and len(value) > 80:
        return repr(value[:60]) + f"... ({len(value)} characters)"
    if isinstance(value, str | int | float):
        return repr(value)
    return str(value)
