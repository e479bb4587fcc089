"""Task files: one problem in a ``task.toml`` (DESIGN.md §9; paper §1, figure 1: an agent in
front of a table, told to pick up the block under it).

:func:`load_task` reads the file with :mod:`tomllib` and returns a frozen :class:`Task`
(:mod:`posplan.world.task`): the goal in the rule language, the extra rule files, the agent
(:class:`AgentSpec`) and the scene (:class:`~posplan.world.scene.Scene`). Units in the file
are metres and degrees, z up; the scene holds metres and 4 × 4 transforms, the agent its
heading in both degrees and radians.
Every mistake is one :class:`TaskError` (defined beside the checks, in
:mod:`posplan.world.validation`) naming the file, the entry and the field, e.g.
``task.toml: object 'table', part 'leg1': cylinder.radius must be positive, got -0.03``.
``docs/task-file.md`` lists every field and its range. The fields are read by
:mod:`posplan.world.fields`, the objects and their parts by :mod:`posplan.world.scene_entries`,
the meshes by :mod:`posplan.world.meshfile`; the geometric
checks (an agent standing inside an object, interpenetrating objects) are in
:mod:`posplan.world.validation`.

The file itself is read through :mod:`posplan.input_files` (a regular file within
``POSPLAN_MAX_TASK_MB``), and the files it names, ``rules`` and each part's ``mesh``, must
lie inside the *allowed folders*: the task file's folder (and every folder below it), the
standard library, and the folders of ``search_path`` (the command line's ``--path``).
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import Any

from posplan.errors import UsageError, did_you_mean
from posplan.world.fields import ANGLE, COORDINATE, show
from posplan.world.scene import Scene
from posplan.world.scene_entries import SceneReader
from posplan.world.task import AgentSpec, Task
from posplan.world.validation import TaskError

__all__ = ["load_task"]


#: Where tomllib's messages put the place of the error.
_AT = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")
_AT_END = re.compile(r"\s*\(at end of document\)\s*$")


#: The largest seed: numpy's legacy generators and many solvers take 32-bit seeds.
SEED_MAX = 2**32 - 1


def load_task(
    path: str | os.PathLike[str],
    *,
    search_path: Sequence[str | os.PathLike[str]] = (),
    solvers: Collection[str] | None = None,
) -> Task:
    """Read, check and build the task of ``path``; raise :class:`TaskError` at the first
    problem (syntax, a field, a missing file, a file outside the allowed folders, an agent
    standing inside an object, two objects interpenetrating). ``search_path`` holds the
    folders besides the task's own from which its ``rules`` and meshes may come (``--path``).

    ``solvers`` are the names of the positioner backends installed here
    (:func:`posplan.solvers.registry.solver_infos`): a ``[task] solver`` that is not one of
    them is a mistake of the file, at that field. The world does not know the backends (they
    are a later stage), so the caller that loads a task to plan it passes their names; with
    None any name is read, and the solvers' registry refuses an unknown one when it plans.
    """
    path = Path(path)
    extra = tuple(Path(p).resolve() for p in search_path)
    known = None if solvers is None else tuple(solvers)
    return _Reader(path, extra, known).task(_parse(path, _read(path)))


def _read(path: Path) -> str:
    from posplan.input_files import read_text

    try:
        return read_text(path, "task")
    except UsageError as exc:  # the same words, as a TaskError about the file
        raise TaskError(path, str(exc).removeprefix(f"{path}: ")) from None


def _parse(path: Path, text: str) -> dict[str, Any]:
    """The TOML document; a syntax error names its line and column."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = getattr(exc, "msg", None) or str(exc)
        line, column = getattr(exc, "lineno", None), getattr(exc, "colno", None)
        lines = text.split("\n")
        if (m := _AT.search(message)) is not None:
            line, column = int(m[1]), int(m[2])
            message = message[: m.start()]
        elif (m := _AT_END.search(message)) is not None:
            message = message[: m.start()]
            line, column = len(lines), len(lines[-1]) + 1
            if not lines[-1] and len(lines) > 1:  # the final newline: point after the last text
                line, column = len(lines) - 1, len(lines[-2]) + 1
        if line is None:
            raise TaskError(path, f"TOML syntax error: {message}") from None
        source_line = lines[line - 1] if 0 < line <= len(lines) else ""
        raise TaskError(
            path,
            f"TOML syntax error: {message[0].lower()}{message[1:]}",
            line=line,
            column=column or 1,
            source_line=source_line,
        ) from None
    except ValueError:  # Python's cap on the digits of an integer it converts
        message = "a number has more than 4,300 digits; numbers here are metres, degrees, kg"
        raise TaskError(path, message) from None


TOP_FIELDS = ("task", "agent", "object")
TASK_FIELDS = ("goal", "rules", "solver", "seed", "description")
AGENT_FIELDS = ("name", "sex", "stature", "mass", "percentile", "position", "facing", "profiles")


class _Reader(SceneReader):
    """Turns the TOML document into a :class:`Task`, entry by entry; the files it names
    must lie in :attr:`roots`.
    """

    def __init__(
        self, path: Path, search_path: tuple[Path, ...], solvers: tuple[str, ...] | None
    ) -> None:
        from posplan.compiler.imports import stdlib_dir

        super().__init__(path)
        self.search_path = search_path
        self.solvers = solvers
        self.roots = [path.parent, stdlib_dir(), *search_path]

    def task(self, data: dict[str, Any]) -> Task:
        self.fields(data, None, TOP_FIELDS, what="table")
        raw = self.table(data.get("task", {}), "[task]", None, "[task]")
        self.fields(raw, "[task]", TASK_FIELDS)
        goal = self.goal(raw.get("goal"))
        rules = self.rules(raw.get("rules", []))
        solver = self.solver(raw["solver"]) if "solver" in raw else None
        seed = None
        if "seed" in raw:
            seed = raw["seed"]
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise self.fail(
                    "[task]", "seed", f"seed must be a non-negative integer, got {show(seed)}"
                )
            if seed > SEED_MAX:
                message = f"seed must be at most {SEED_MAX}, got {show(seed)}"
                raise self.fail("[task]", "seed", message)
        description = self.string(raw.get("description", ""), "[task]", "description")
        agent = self.agent(self.table(data.get("agent", {}), "[agent]", None, "[agent]"))
        scene = self.scene(data.get("object", []), agent.name)
        self.placement(agent, scene)
        extra = self.search_path
        return Task(self.path, goal, rules, agent, scene, solver, seed, description, extra)

    def goal(self, value: Any) -> str:
        example = 'goal = "pick-up(agent, block)"'
        if value is None:
            raise self.fail(
                "[task]",
                "goal",
                f"goal is missing; write the task's goal in the rule language, e.g. {example}",
            )
        text = self.string(value, "[task]", "goal").strip()
        if not text:
            raise self.fail("[task]", "goal", f"goal is empty; write e.g. {example}")
        from posplan.dsl.parser import parse_goal
        from posplan.errors import SourceError

        try:
            parse_goal(text)
        except SourceError as exc:
            d = (exc.errors or exc.diagnostics)[0]
            raise self.fail(
                "[task]",
                "goal",
                f"goal {text!r} does not parse: at {d.line}:{d.column}: {d.message}",
                d.hint,
            ) from None
        return text

    def rules(self, value: Any) -> tuple[Path, ...]:
        if not isinstance(value, list):
            raise self.fail(
                "[task]", "rules", f"rules must be a list of file names, got {show(value)}"
            )
        out = []
        for i, name in enumerate(value):
            name = self.string(name, "[task]", f"rules[{i}]")
            target = self.path.parent / name
            self.inside(target, self.roots, "[task]", f"rules[{i}]", name)
            if not target.exists():
                raise self.fail(
                    "[task]",
                    f"rules[{i}]",
                    f"rules[{i}] {name!r}: no such file (looked for {target})",
                )
            if not target.is_file():
                raise self.fail(
                    "[task]", f"rules[{i}]", f"rules[{i}] {name!r} is a folder, not a .rules file"
                )
            out.append(target.resolve())
        return tuple(out)

    def solver(self, value: Any) -> str:
        name = self.string(value, "[task]", "solver")
        known = self.solvers
        if known is not None and name not in known:
            hint = did_you_mean(name, known, quote="'")
            guess = f"; {hint}" if hint else ""
            raise self.fail(
                "[task]",
                "solver",
                f"unknown solver {name!r}{guess} "
                f"(`posplan solvers` lists them: {', '.join(known)})",
            )
        return name

    def agent(self, raw: dict[str, Any]) -> AgentSpec:
        from posplan.body.anthropometry import BodyError, measures

        entry = "[agent]"
        self.fields(raw, entry, AGENT_FIELDS)
        name = self.name(raw.get("name", "agent"), entry)
        sex = self.string(raw.get("sex", "male"), entry, "sex")
        given = {
            f: self.number(raw[f], entry, f, unit, finite=False)
            for f, unit in (("stature", "[m]"), ("mass", "[kg]"), ("percentile", ""))
            if f in raw
        }
        try:
            m = measures(given.get("stature"), given.get("mass"), sex, given.get("percentile"))
        except BodyError as exc:
            field = str(exc).split(":", 1)[0]
            raise self.fail(entry, field, str(exc)) from None
        at = raw.get("position", [0.0, 0.0])
        position = self.vector(at, entry, "position", 2, "[m]", within=COORDINATE)
        facing = self.number(raw.get("facing", 0.0), entry, "facing", "[deg]", within=ANGLE)
        profiles = raw.get("profiles", [])
        if not isinstance(profiles, list):
            raise self.fail(
                entry, "profiles", f"profiles must be a list of profile names, got {show(profiles)}"
            )
        names = tuple(self.name(p, entry, f"profiles[{i}]") for i, p in enumerate(profiles))
        for i, p in enumerate(names):
            if p in names[:i]:
                raise self.fail(entry, f"profiles[{i}]", f"profiles[{i}] {p!r} is listed twice")
        return AgentSpec(
            name,
            m.sex,
            m.stature,
            m.mass,
            m.percentile,
            position,  # type: ignore[arg-type]
            facing,
            math.radians(facing),
            names,
        )

    def placement(self, agent: AgentSpec, scene: Scene) -> None:
        """The agent stands clear of every object; objects touch but do not interpenetrate."""
        from posplan.world import validation as check

        hit = check.agent_conflict(scene, agent.position, agent.stature)
        if hit is not None:
            part, gap = hit
            where = f"position {show(list(agent.position))} stands inside object {part.object!r}"
            if gap <= 1e-9:
                raise self.fail(
                    "[agent]",
                    "position",
                    f"{where}: the agent's vertical axis passes through its part {part.name!r}",
                )
            raise self.fail(
                "[agent]",
                "position",
                f"{where}: its part {part.name!r} is "
                f"{gap:.3f} m from the agent's vertical axis, inside the standing "
                f"figure's {check.FOOTPRINT_RADIUS:g} m footprint",
            )
        overlap = check.first_overlap(scene)
        if overlap is not None:
            a, b, depth = overlap
            raise self.fail(
                f"object {b.object!r}, part {b.name!r}",
                None,
                f"interpenetrates object {a.object!r}, part {a.name!r} by "
                f"{depth * 1000:.1f} mm; objects may touch (within "
                f"{check.TOUCH * 1000:g} mm) but not overlap",
            )
