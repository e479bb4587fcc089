"""Checking a task file's goal against the rules and the scene before planning (DESIGN.md
§9 and §11: bad input is named at load, with the file and the field).

A goal such as ``pick-up(agent, block)`` must name a task the compiled rules declare
(``task pick-up(Ag, Obj): ...``), with that task's number of arguments, and each argument
must be what the task uses it as: the agent's name where the task's variable is an agent,
an object of the scene where it is an object, a part of the figure where it is one. What
an argument is used as is read from the rules, not from a list in Python: the parameter
types of the relations the task (and, a few levels down, the rules its goals reduce by)
queries with that variable (``goal-position-of(Object: object, ...)``), the agent of an
``achieve(Ag, ...)`` and of a part path ``Ag.Hand``, and the part of that path. An argument
the rules never type is left to the planner. Every mistake is a
:class:`~posplan.world.validation.TaskError` naming ``<task file>: [task]: goal`` (exit 2),
with a "did you mean" where a name is close.
"""

from __future__ import annotations

from collections.abc import Iterator

from posplan.compiler.lower import ClauseScope
from posplan.compiler.program import Program
from posplan.compiler.terms import PART, Struct, Term, Var
from posplan.compiler.writer import pretty
from posplan.dsl.parser import parse_goal
from posplan.errors import SourceError, did_you_mean
from posplan.world.task import Task
from posplan.world.validation import TOUCH, TaskError

#: The argument kinds a goal's arguments are checked as (the prelude's parameter types).
CHECKED = ("agent", "object")
#: How many levels of rules below the task are read for the kinds of its variables.
DEPTH = 4


def check_goal(task: Task, program: Program) -> None:
    """Raise a :class:`TaskError` at ``[task] goal`` when ``task.goal`` names no task of
    ``program``, has the wrong number of arguments, or names a missing agent, object or part.
    """
    try:
        goal = ClauseScope().term(parse_goal(task.goal, str(task.path)))
    except SourceError as exc:  # the loader parses it first; a caller may not have
        raise _fail(task, f"`{task.goal}` does not parse: {exc.errors[0].message}") from None
    name = goal.name if isinstance(goal, Struct) else goal
    args = goal.args if isinstance(goal, Struct) else ()
    if not isinstance(name, str):
        raise _fail(task, f"`{task.goal}` is not a task such as `pick-up(agent, block)`")
    declared = program.tasks.get(f"{name}/{len(args)}")
    if declared is None:
        raise _unknown_task(task, program, name, len(args))
    kinds = _kinds(program, declared.pattern, declared.body)
    pattern = declared.pattern.args if isinstance(declared.pattern, Struct) else ()
    for i, (given, wanted) in enumerate(zip(args, pattern), 1):
        if isinstance(wanted, Var) and not isinstance(given, Var):
            _check_argument(task, program, name, i, given, kinds.get(wanted.slot, set()))


def _unknown_task(task: Task, program: Program, name: str, arity: int) -> TaskError:
    known = sorted(program.tasks)
    listed = ", ".join(known) or "none"
    arities = sorted(int(k.rsplit("/", 1)[1]) for k in known if k.rsplit("/", 1)[0] == name)
    if arities:
        counts = " or ".join(map(str, arities))
        return _fail(
            task,
            f"the task `{name}` takes {counts} argument(s), not {arity}",
            f"the rules define the tasks {listed}",
        )
    guess = did_you_mean(name, sorted({k.rsplit("/", 1)[0] for k in known}))
    return _fail(
        task,
        f"no task `{name}/{arity}` in the rules" + (f"; {guess}" if guess else ""),
        f"the rules define the tasks {listed}; a rule file listed in [task] rules "
        f"may declare more, e.g. `task {name}(Ag, Obj): ...`",
    )


def _check_argument(
    task: Task, program: Program, name: str, i: int, given: Term, kinds: set[str]
) -> None:
    agent = task.agent.name
    objects = [o.name for o in task.scene.objects]
    where = f"argument {i} of `{name}`"
    if "agent" in kinds and "object" in kinds and (given == agent or given in objects):
        return
    if "agent" in kinds and given != agent:
        raise _fail(
            task,
            f"{where} must be the agent, `{agent}` ([agent] name), not `{pretty(given)}`",
            "the scene has one agent",
        )
    if "object" in kinds and given not in objects:
        what = "the agent" if given == agent else f"`{pretty(given)}`"
        guess = did_you_mean(given, objects) if isinstance(given, str) else None
        listed = ", ".join(f"`{o}`" for o in objects) or "no objects"
        raise _fail(
            task,
            f"{where} must be an object of the scene, not {what}" + (f"; {guess}" if guess else ""),
            f"the scene has {listed}",
        )
    if "part" in kinds and given not in program.parts:
        guess = did_you_mean(str(given), sorted(program.parts))
        raise _fail(
            task,
            f"{where} must be a part of the figure such as `right_hand`, not "
            f"`{pretty(given)}`" + (f"; {guess}" if guess else ""),
        )


def _fail(task: Task, message: str, hint: str | None = None) -> TaskError:
    return TaskError(task.path, f"goal: {message}", entry="[task]", field="goal", hint=hint)


# --- what the rules use a variable as ---------------------------------------------------


def _kinds(program: Program, pattern: Term, body: tuple) -> dict[int, set[str]]:
    """The kinds (``agent``, ``object``, ``part``) each variable slot of a task is used as,
    in ``body`` and, down to :data:`DEPTH` levels, in the rules that reduce its goals.
    """
    out: dict[int, set[str]] = {}
    memo: dict[int, dict[int, set[str]]] = {}
    for lit in body:
        _collect(program, lit.term, out, DEPTH, memo)
    return out


def _collect(
    program: Program,
    term: Term,
    out: dict[int, set[str]],
    depth: int,
    memo: dict[int, dict[int, set[str]]],
) -> None:
    for sub in _subterms(term):
        if not isinstance(sub, Struct):
            continue
        if sub.name == PART and len(sub.args) == 2:
            _add(out, sub.args[0], "agent")
            _add(out, sub.args[1], "part")
        elif sub.name == "achieve" and len(sub.args) == 3:
            _add(out, sub.args[0], "agent")
            if depth > 0 and isinstance(sub.args[1], Struct):
                _through_rules(program, sub.args[1], out, depth - 1, memo)
        sig = program.signatures.get(f"{sub.name}/{len(sub.args)}")
        if sig is not None:
            for arg, param in zip(sub.args, sig.params):
                if param.type in CHECKED:
                    _add(out, arg, param.type)


def _through_rules(
    program: Program,
    inner: Struct,
    out: dict[int, set[str]],
    depth: int,
    memo: dict[int, dict[int, set[str]]],
) -> None:
    """The kinds a goal's variables take in the rules whose heads achieve it: a variable
    passed where a head has a variable takes every kind that variable has in any rule.
    """
    entry = program.index.get(f"achieve:{inner.name}/{len(inner.args)}")
    if entry is None:
        return
    for cid in entry.clauses:
        clause = program.clauses[cid]
        head = clause.head.args[1] if isinstance(clause.head, Struct) else None
        if not isinstance(head, Struct) or len(head.args) != len(inner.args):
            continue
        if cid not in memo:
            memo[cid] = {}  # filled below; a rule reached again inside itself adds nothing
            kinds: dict[int, set[str]] = {}
            for lit in clause.body:
                _collect(program, lit.term, kinds, depth, memo)
            memo[cid] = kinds
        for arg, formal in zip(inner.args, head.args):
            if isinstance(formal, Var):
                for kind in memo[cid].get(formal.slot, ()):
                    _add(out, arg, kind)


def _add(out: dict[int, set[str]], term: Term, kind: str) -> None:
    if isinstance(term, Var):
        out.setdefault(term.slot, set()).add(kind)


def _subterms(term: Term) -> Iterator[Term]:
    stack = [term]
    while stack:
        t = stack.pop()
        yield t
        if isinstance(t, Struct):
            stack.extend(t.args)


def check_above_floor(task: Task) -> None:
    """Raise a :class:`TaskError` at the object when a part of it is inside the floor
    (z = 0; deeper than :data:`~posplan.world.validation.TOUCH`): nothing could reach or see
    it there, so the scene, not the plan, is wrong.
    """
    for obj in task.scene.objects:
        low = float(obj.bounds[0][2])
        if low < -TOUCH:
            raise TaskError(
                task.path,
                f"position: the object reaches {-low * 1000:.0f} mm into the floor (its "
                f"lowest point at z = {low:.3f} m); objects rest on the floor (z = 0) or above it",
                entry=f"object {obj.name!r}",
                field="position",
                hint="raise the object's position (or its parts' `at`) so that it is at z >= 0",
            )
