"""The paper's planning procedure ``Plan(CurrGoals, Protection, CurrPlan, Constraints)``
(Jung & Badler 1992, §3.1, Table 6), over a compiled program.

The goal queue is a linked list (a reduction conses the rule's body onto what is left, so
no goal list is ever copied); the search is a recursive generator: each step changes the
state, lets the rest of the plan run (``yield from self.plan(...)``), and undoes its change
when that fails, so backtracking is chronological, as in the paper ("backtrack to the
previous decision point"). Each numbered step of Table 6 is one method of :class:`Planner`
(the action step 2.4 and Check-Consistency-of-Plan are in :mod:`~posplan.planner.actions`),
and every decision is recorded in the goal tree or, when it fails, in the failure record
that :class:`~posplan.planner.records.Explanation` reports.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator, Sequence
from typing import Any

from posplan.compiler.program import Literal, Program
from posplan.planner import actions, constraints
from posplan.planner.arith import EvalError
from posplan.planner.deep import depth_allowed
from posplan.planner.engine import Engine
from posplan.planner.records import PlanResult
from posplan.planner.runtime import Ref, build, deref
from posplan.planner.search import (
    Goal,
    PlanBudgets,
    PlanFailed,
    PlanningError,
    SearchState,
    runtime_first_key,
)
from posplan.planner.solver import ConstraintSolver
from posplan.planner.temporal import Difference
from posplan.planner.timing import OrderingError, ordering
from posplan.planner.world import World, fact_key
from posplan.planner.writer import pretty

__all__ = ["Goal", "PlanBudgets", "PlanFailed", "Planner"]


class Planner(SearchState):
    """Plans for task goals over a compiled program, a simulated world and solvers.

    ``profiles`` re-order the alternatives by the agent's comfort (paper §2.2 rule 6, §4).
    """

    def __init__(
        self,
        program: Program,
        world: World | None = None,
        solvers: Sequence[ConstraintSolver] = (),
        budgets: PlanBudgets | None = None,
        profiles: Sequence[str] = (),
    ) -> None:
        if profiles:
            program = program.with_profiles(tuple(profiles))
        engine = Engine(program)
        super().__init__(program, engine, world or World(), list(solvers), budgets or PlanBudgets())

    # --- entry points --------------------------------------------------------------------

    def plan_task(self, text: str) -> PlanResult:
        """Plan for a task goal such as ``touch(ag, block)`` (a ``task`` of the rules)."""
        plans = self.solutions_for_task(text)
        try:
            for result in plans:
                return result
        finally:
            plans.close()  # the world, the trail and the network go back as they were
        raise PlanFailed(self.explanation())

    def solutions_for_task(self, text: str) -> Iterator[PlanResult]:
        task, term, names = self.parse_task(text)
        frame: list[Any] = [None] * len(task.var_names)
        user: list[Any] = [None] * len(names)
        self.reset()
        start = self.save()
        head = build(task.pattern, frame)
        self.root.term = build(term, user)
        if not self.unify(head, self.root.term):  # the task's own pattern may be specific
            self.restore(start)
            raise PlanFailed(self.explanation(f"the task {text} does not match its declaration"))
        self.bindings_of = [(n, user[i]) for i, n in enumerate(names) if n != "_"]
        self.task_names = task.var_names
        for name, ref in self.bindings_of:
            if type(ref) is Ref:
                self.var_names[id(ref)] = (ref, name)
        yield from self._run(task.body, frame, start)

    def solutions_for(
        self, body: Sequence[Literal], var_names: Sequence[str]
    ) -> Iterator[PlanResult]:
        """Plan for compiled literals (a task body, or a goal compiled by the embedder)."""
        self.reset()
        start = self.save()
        frame: list[Any] = [None] * len(var_names)
        self.bindings_of = [(n, None) for n in var_names]
        for i, n in enumerate(var_names):
            frame[i] = Ref()
            self.bindings_of[i] = (n, frame[i])
        self.task_names = tuple(var_names)
        yield from self._run(body, frame, start)

    def _run(self, body: Sequence[Literal], frame: list[Any], start: tuple) -> Iterator[PlanResult]:
        """Plan for ``body``; when the caller is done, every change since ``start`` (a
        :meth:`save`) is undone, so the world is as it was before planning.
        """
        self.deadline = time.perf_counter() + self.budgets.seconds
        queue = self.push_body(body, frame, self.root, None, None, self.task_names)
        # Each step nests a generator or two: allow as many frames as the thread can hold.
        saved_limit = sys.getrecursionlimit()
        frames = depth_allowed(3 * self.budgets.steps + 100)
        try:
            for _ in self.plan(queue):
                yield self.snapshot()
        except RecursionError:
            raise PlanningError(
                f"the plan nests deeper than this thread allows ({frames} frames, "
                f"{self.steps} steps); run it inside posplan.planner.deep.run_deep"
            ) from None
        finally:
            sys.setrecursionlimit(saved_limit)
            self.restore(start)

    # --- Plan ------------------------------------------------------------------------------

    def plan(self, queue: tuple | None) -> Iterator[None]:
        """Table 6, step 1: done when no goal is left (and no constraint is pending);
        otherwise solve a constraint group that is ready, or take the first goal.
        """
        self.tick(queue)
        group = constraints.ready_group(self, queue)
        if group is not None:
            yield from constraints.solve_group(self, group, queue)
            return
        if queue is None:
            yield None
            return
        goal, rest = queue
        step = self.STEPS[goal.kind]
        yield from step(self, goal, rest)

    # 2.1 Querying ---------------------------------------------------------------------------

    def step_query(self, goal: Goal, rest: tuple | None) -> Iterator[None]:
        """``?G``: true in the current world (or by the Horn rules); ``?not G`` by negation
        as failure. On failure, back to the previous decision.
        """
        term = deref(goal.term)
        if type(term) is tuple and term[0] == "holdat" and len(term) == 3:
            term = term[1]
        mark = self.save()
        node = self.open(goal, "query")
        if goal.negated:
            found = next(iter(self.ask(term)), False) is not False
            self.restore_bindings(mark)
            if found:
                self.fail(goal, f"?not {self.text(term)}: it holds in the world")
            else:
                yield from self.plan(rest)
            self.restore(mark)
            return
        answered = False
        for _ in self.ask(term):
            answered = True
            node.how = "query"
            yield from self.plan(rest)
        self.restore(mark)
        if not answered and constraints.deferrable(self, term):
            yield from constraints.step_defer(self, goal, rest, how="deferred query")
            return
        if not answered:
            by = "by the rules" if fact_key(term) in self.engine.names else "in the world"
            self.fail(goal, f"?{self.text(term)} has no answer {by}")

    def ask(self, term: Any) -> Iterator[None]:
        """Each way ``term`` holds: the Horn rules, the world's facts, a plug-in relation."""
        term = deref(term)
        key = fact_key(term)
        args = term[1:] if type(term) is tuple else ()
        if key in self.engine.names:
            gen = self.engine.ns[self.engine.names[key]](*args, 0)
            yield from self.engine.run(gen, [])
            return
        for fact in self.world.facts(key):
            mark = len(self.trail)
            if self.unify(term, fact):
                yield None
            self.undo_to(mark)
        spec = self.world.relations.get(key)
        if spec is not None:
            for answer in self.world.answers(spec, args):
                mark = len(self.trail)
                if all(self.unify(a, build(v, [])) for a, v in zip(args, answer)):
                    yield None
                self.undo_to(mark)

    # 2.2 Temporal orderings ----------------------------------------------------------------

    def step_ordering(self, goal: Goal, rest: tuple | None) -> Iterator[None]:
        """``T1 < T2``, ``T3 - T2 >= 0.5``...: into the temporal network, if consistent."""
        term = deref(goal.term)
        mark = self.save()
        try:
            diff = ordering(term[0], term[1], term[2], self.clock)
        except OrderingError as e:
            self.restore(mark)
            raise self.error(goal, str(e)) from None
        if goal.negated:
            diff = _negate(diff)
        if self.stn.add(diff):
            self.open(goal, "ordering")
            yield from self.plan(rest)
        else:
            why = self.stn.conflict(diff)
            self.fail(goal, f"inconsistent ordering: {why or diff}")
        self.restore(mark)

    # 2.3 and 3: goals and conditions ---------------------------------------------------------

    def step_goal(self, goal: Goal, rest: tuple | None) -> Iterator[None]:
        """``achieve(Ag, G, [T1, T2])``: met in the world (2.3, G protected over the
        interval), or reduced by a rule (3), alternatives in comfort order; a goal no rule
        reduces is a constraint (4). A plain Horn goal is asked of the rules.
        """
        term = deref(goal.term)
        if not (type(term) is tuple and term[0] == "achieve" and len(term) == 4):
            yield from self._horn_goal(goal, term, rest)
            return
        agent, inner, interval = term[1], deref(term[2]), term[3]
        times = self.interval_points(interval)
        if times is None:
            raise self.error(goal, "the interval of an achieve goal is a list [T1, T2]")
        yield from self._reduce(goal, rest, agent, inner, times, term)

    def step_condition(self, goal: Goal, rest: tuple | None) -> Iterator[None]:
        """``holdat(F, T)``: F holds in the world at T (2.3, protected until T), or is
        achieved by the rules that achieve F, by time T.
        """
        term = deref(goal.term)
        inner, at = deref(term[1]), term[2]
        end = self.clock.point(at)
        agent = goal.agent if goal.agent is not None else Ref()
        # Held in the world: protected at T. Achieved by a rule: over [T0, T], T0 new.
        yield from self._reduce(goal, rest, agent, inner, (end, end), None, (Ref(), end))

    def _reduce(self, goal: Goal, rest, agent, inner, times, achieve_term,
                rule_times=None) -> Iterator[None]:  # fmt: skip
        alternatives: list[tuple[str, str]] = []
        # 2.3: the condition already holds in the world; protect it.
        mark = self.save()
        held = False
        for _ in self.ask(inner):
            held = True
            node = self.open(goal, "world")
            if self.protect(inner, times, goal, agent, node):
                self.last_reason = None
                yield from self.plan(rest)
            else:
                self.fail(goal, f"{self.text(inner)} cannot be protected over its interval")
            alternatives.append((f"held in the world as {self.text(inner)}", self.why()))
            self.restore(mark)
        self.restore(mark)
        # 3: the rules whose heads match, cheapest first.
        key, first = self.goal_key_of(inner)
        entry = self.program.index.get(key)
        if entry is None:
            if held:
                self.fail(goal, f"no alternative achieves {self.text(inner)}", alternatives)
                return
            if achieve_term is not None:
                yield from constraints.step_defer(self, goal, rest, how="constraint")
            else:
                why = f"{self.text(inner)} does not hold and no rule achieves it"
                self.fail(goal, why, alternatives)
            return
        if achieve_term is not None:
            call = achieve_term
        else:
            call = ("achieve", agent, inner, self.interval_term(rule_times or times))
        for cid in entry.candidates(first):
            clause = self.program.clauses[cid]
            name = clause.name or f"rule at {clause.origin}"
            mark = self.save()
            frame: list[Any] = [None] * clause.nvars
            if not self.unify(build(clause.head, frame), call):
                alternatives.append((name, "its head does not match"))
                self.restore(mark)
                continue
            node = self.open(goal, "rule", clause)
            # Once the body is reduced, the achieved condition is protected (Table 6's
            # Protection holds "achieved goal conditions") if the world shows it holds.
            done = Goal("achieved", (inner, times[1]), False, goal.origin, node, goal.depth, agent)
            queue = self.push_body(clause.body, frame, node, (done, rest), agent,
                                   clause.var_names)  # fmt: skip
            self.last_reason = None
            yield from self.plan(queue)
            alternatives.append((name, self.why()))
            self.restore(mark)
        if not alternatives:
            self.fail(goal, f"no rule for {self.text(inner)} matches it")
        else:
            self.fail(goal, f"no alternative achieves {self.text(inner)}", alternatives)

    def _horn_goal(self, goal: Goal, term: Any, rest) -> Iterator[None]:
        mark = self.save()
        self.open(goal, "query")
        found = False
        for _ in self.ask(term):
            found = True
            yield from self.plan(rest)
        self.restore(mark)
        if not found:
            self.fail(goal, f"{self.text(term)} has no solution")

    def step_achieved(self, goal: Goal, rest: tuple | None) -> Iterator[None]:
        """After a rule's body: protect the condition it achieved, at the interval's end."""
        inner, end = goal.term
        mark = self.save()
        if next(iter(self.ask(inner)), False) is not False:
            self.restore_bindings(mark)
            if not self.protect(inner, (end, end), goal, goal.agent, goal.parent):
                self.fail(goal, f"{self.text(inner)} cannot be protected")
                self.restore(mark)
                return
        else:
            self.restore_bindings(mark)
        yield from self.plan(rest)
        self.restore(mark)

    # builtins ----------------------------------------------------------------------------------

    def step_builtin(self, goal: Goal, rest: tuple | None) -> Iterator[None]:
        mark = self.save()
        try:
            ok = self.builtin(deref(goal.term))
        except EvalError as e:
            self.restore(mark)
            raise self.error(goal, f"arithmetic: {e.message}") from None
        if goal.negated:
            self.restore_bindings(mark)
            ok = not ok
        if ok:
            self.open(goal, "builtin")
            yield from self.plan(rest)
        else:
            self.fail(goal, f"{'not ' if goal.negated else ''}{self.text(goal.term)} is false")
        self.restore(mark)

    STEPS = {
        "query": step_query,
        "ordering": step_ordering,
        "goal": step_goal,
        "condition": step_condition,
        "action": actions.step_action,
        "constraint": constraints.step_defer,
        "builtin": step_builtin,
        "achieved": step_achieved,
    }

    # helpers ----------------------------------------------------------------------------------

    def goal_key_of(self, inner: Any) -> tuple[str, str | None]:
        inner = deref(inner)
        if type(inner) is tuple:
            return f"achieve:{inner[0]}/{len(inner) - 1}", runtime_first_key(inner)
        return f"achieve:{inner}/0", None

    def text(self, t: Any) -> str:
        from posplan.planner.runtime import resolve

        return pretty(resolve(t), max_chars=160)


def _negate(d: Difference) -> Difference:
    if d.lo == d.hi:
        raise OrderingError("a negated equality of times is not an ordering")
    if d.hi != float("inf"):
        return Difference(d.i, d.j, lo=d.hi, lo_strict=not d.hi_strict)
    return Difference(d.i, d.j, hi=d.lo, hi_strict=not d.lo_strict)


def plan_task(program: Program, text: str, **options: Any) -> PlanResult:
    """Convenience: plan for ``text`` with a :class:`Planner` made from ``options``."""
    return Planner(program, **options).plan_task(text)
