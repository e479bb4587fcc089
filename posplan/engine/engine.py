"""The Horn engine: solving pure Horn goals over a compiled program (paper §3.1: queries
against the rules, and the resolution that goal reduction is built on).

:class:`Engine` compiles the program's pure predicates once into Python generators
(:mod:`posplan.engine.codegen`; a predicate of facts becomes a table of data,
:mod:`posplan.engine.fact_table`) and then answers goals in the order Prolog would, with
step, depth and wall-time budgets whose exhaustion is a :class:`BudgetExceeded` naming the
goal and the chain of predicates that led to it. The same step and time budgets bound the
compiling itself (:class:`~posplan.engine.errors.CompileBudget`). Every name in the
generated code is made from an integer: ``p17`` is predicate number 17 of ``_keys``.
"""

from __future__ import annotations

import bisect
import itertools
import sys
import time
from collections.abc import Iterator, Sequence
from typing import Any

from posplan.compiler.program import Clause, Program
from posplan.compiler.prolog import pure_predicates
from posplan.compiler.terms import Str, Struct, Term, Var, indicator
from posplan.engine import codegen, predicates
from posplan.engine.arith import EvalError, check_float, evaluate
from posplan.engine.deep import depth_allowed
from posplan.engine.errors import (
    KEPT_FRAMES,
    BudgetExceeded,
    Budgets,
    CompileBudget,
    EngineError,
    EvaluationError,
    Frame,
    NotHornError,
    goal_text,
)
from posplan.engine.fact_table import FactTable
from posplan.engine.query import CompiledGoal, compile_goal
from posplan.engine.runtime import (
    CyclicTermError,
    Ref,
    RTerm,
    build,
    compare,
    make_unify,
    resolve,
)
from posplan.engine.segments import split_long_bodies

__all__ = ["Engine", "values_of"]
from posplan.engine.answers import answer_texts


class Engine:
    """A compiled program's pure Horn part, ready to answer goals.

    >>> from posplan.compiler.compile import compile_text
    >>> engine = Engine(compile_text("no prelude. app([], L, L). "
    ...     "app([H|T], L, [H|R]) :- app(T, L, R)."))
    >>> [s["X"] for s in engine.solve_text("app(X, Y, [1, 2])")][:2]
    ['[]', '[1]']
    """

    def __init__(
        self, program: Program, budgets: Budgets | None = None, started: float | None = None
    ) -> None:
        """``started``: when the clock of the time budget started (``time.perf_counter``),
        if earlier stages (reading and compiling the rules) are to count against it.
        """
        self.program = program
        self.budgets = budgets or Budgets()
        self.pure = pure_predicates(program)
        self.trail: list[Ref] = []
        self.steps = 0
        self._deadline = 0.0
        self.ns: dict[str, Any] = {}
        #: Goal key -> the name of its generated function, ``p<number>``: the number is the
        #: key's place in ``_keys``, so no name in the generated code comes from the program.
        self.names: dict[str, str] = {}
        self._keys: list[str] = []
        self._queries = 0
        self._segments = itertools.count()  # numbers the `$segN` of long bodies
        # Per generated file: where each clause's code starts, and function -> predicate.
        self._lines: dict[str, list[tuple[int, int]]] = {}
        self._functions: dict[str, tuple[str, dict[int, Clause]]] = {}
        self._by_id = {c.id: c for c in program.clauses}
        self._compile(time.perf_counter() if started is None else started)

    # --- compilation ---------------------------------------------------------------

    def _number(self, key: str) -> int:
        """A new number for predicate ``key`` (of the program or of a goal)."""
        self._keys.append(key)
        return len(self._keys) - 1

    def _compile(self, started: float) -> None:
        program = self.program
        keys = [k for k in program.index if k in self.pure]
        for ind in program.dynamic:  # declared dynamic, no clauses: simply empty
            if ind not in program.index:
                keys.append(ind)
        budget = CompileBudget(self.budgets, started)
        groups: dict[str, list[Clause]] = {}
        for key in keys:
            entry = program.index.get(key)
            clauses = [program.clauses[i] for i in entry.clauses] if entry else []
            groups[key], aux = split_long_bodies(clauses, self._segments)
            for c in aux:
                groups[c.key] = [c]
            budget.spend(len(clauses), "indexing the clauses")
        for key in groups:
            self.names[key] = codegen.function_name(self._number(key))
        em = codegen.Emitter()
        tables: list[tuple[str, list[Clause]]] = []
        for key, clauses in groups.items():
            arity = int(key.rsplit("/", 1)[1])
            fname = self.names[key]
            if predicates.as_table(clauses, arity):
                predicates.table_source(em, fname, arity, clauses)
                for c in clauses:
                    if c.body:
                        predicates.clause_function(em, self.names, fname, c, arity)
                        budget.spend(len(c.body), "generating the code of rules")
                tables.append((fname, clauses))
                budget.spend(len(clauses), "storing fact tables")
            else:
                predicates.predicate_source(em, self.names, key, arity, clauses)
                budget.spend(sum(1 + len(c.body) for c in clauses), "generating the code of rules")
        self.ns = self._namespace(em)
        self._exec(em, "<posplan engine>", self.names)
        for fname, clauses in tables:
            self.ns[fname.replace("p", "t", 1)] = self._table(fname, clauses)

    def _namespace(self, em: codegen.Emitter) -> dict[str, Any]:
        trail = self.trail
        ns: dict[str, Any] = {
            "Ref": Ref,
            "Str": Str,
            "TR": trail,
            "push": trail.append,
            "unify": make_unify(trail, self._check_time),
            "compare": compare,
            "ev": evaluate,
            "chk": check_float,
            "build": build,
            "STEPS": 0,
            "LIMIT": 0,
            "MAXDEPTH": self.budgets.depth,
            "tick": self._tick,
        }
        for name, value in em.values.items():
            ns[name] = value
        return ns

    def _table(self, fname: str, clauses: list[Clause]) -> FactTable:
        """The table of a table predicate: facts as data, rules as their clause functions."""
        rules = {c.id: self.ns[f"{fname}_c{c.id}"] for c in clauses if c.body}
        return FactTable(_arity(clauses), clauses, rules, self.ns["unify"], self.trail.append)

    def _check_time(self) -> None:
        """Called by a long unification: the time budget holds inside one step too."""
        if time.perf_counter() > self._deadline:
            raise BudgetExceeded(
                "seconds", self.budgets.seconds, "a unification of two cyclic or huge terms"
            )

    def _tick(self, number: int, args: tuple, depth: int) -> None:
        """Called when a budget check trips: raise, or schedule the next time check."""
        key = self._keys[number]
        ns = self.ns
        steps = ns["STEPS"]
        if depth > ns["MAXDEPTH"]:
            raise BudgetExceeded("depth", ns["MAXDEPTH"], goal_text(key, args))
        if steps > self.budgets.steps:
            raise BudgetExceeded("steps", self.budgets.steps, goal_text(key, args))
        if time.perf_counter() > self._deadline:
            raise BudgetExceeded("seconds", self.budgets.seconds, goal_text(key, args))
        ns["LIMIT"] = min(self.budgets.steps, steps + 20_000)

    # --- solving ---------------------------------------------------------------------

    def compile_goal(self, goal: CompiledGoal) -> Any:
        """A generator function for a compiled goal (and its auxiliary clauses), taking
        one argument per variable of the goal and the depth.
        """
        self._queries += 1
        em = codegen.Emitter(prefix=f"Q{self._queries}_")
        names = dict(self.names)
        clauses, segments = split_long_bodies([goal.clause, *goal.aux], self._segments)
        goal = CompiledGoal(clauses[0], (*clauses[1:], *segments), goal.text)
        # The goal's own `$negN` and segments, not the program's of the same name.
        for c in (goal.clause, *goal.aux):
            names[c.key] = codegen.function_name(self._number(c.key))
        for c in (goal.clause, *goal.aux):
            for lit in c.body:
                if lit.kind == "builtin":
                    continue
                key = indicator(lit.term)
                if lit.kind not in ("goal", "query") or key not in names:
                    raise NotHornError(key or "?", lit.origin, lit.kind)
        for c in (goal.clause, *goal.aux):
            arity = len(c.head.args) if isinstance(c.head, Struct) else 0
            predicates.predicate_source(em, names, c.key, arity, [c])
        for name, value in em.values.items():
            self.ns[name] = value
        local = {c.key: names[c.key] for c in (goal.clause, *goal.aux)}
        self._exec(em, f"<posplan goal {self._queries}>", local, (goal.clause, *goal.aux))
        return self.ns[names[goal.clause.key]]

    def _exec(
        self,
        em: codegen.Emitter,
        filename: str,
        names: dict[str, str],
        extra: tuple[Clause, ...] = (),
    ) -> None:
        exec(compile("\n".join(em.lines), filename, "exec"), self.ns)
        self._lines[filename] = sorted(em.clause_lines)
        by_id = self._by_id
        if extra:
            by_id = {**by_id, **{c.id: c for c in extra}}
        for key, fname in names.items():
            self._functions[fname] = (key, by_id)

    def solve(self, goal: CompiledGoal) -> Iterator[list[Ref]]:
        """Solutions of a compiled goal: each is the list of its variables' values
        (run-time terms, valid until the next solution is asked for).
        """
        fn = self.compile_goal(goal)
        refs = [Ref() for _ in range(goal.clause.nvars)]
        yield from self.run(fn(*refs, 0), refs)

    def run(self, gen: Iterator[None], refs: list[Ref]) -> Iterator[list[Ref]]:
        """Drive a compiled goal under the budgets, undoing its bindings at the end."""
        trail = self.trail
        mark = len(trail)
        self.ns["STEPS"] = 0
        self.ns["LIMIT"] = min(self.budgets.steps, 20_000)
        saved_limit = sys.getrecursionlimit()
        depth = depth_allowed(self.budgets.depth)
        self.ns["MAXDEPTH"] = depth
        self._deadline = time.perf_counter() + self.budgets.seconds
        try:
            for _ in gen:
                self.steps = self.ns["STEPS"]
                yield refs
                # What the caller did with the solution counts against the clock too.
                if time.perf_counter() > self._deadline:
                    raise BudgetExceeded("seconds", self.budgets.seconds, "the next solution")
        except EngineError as e:
            self._attach_frames(e, e.__traceback__)
            raise
        except EvalError as e:
            hint = "bind its variables first" if e.kind == "instantiation_error" else ""
            err = EvaluationError(f"arithmetic: {e.message}", hint)
            self._attach_frames(err, e.__traceback__)
            raise err from None
        except OverflowError as e:  # inline + - * of an integer too big for a float
            err = EvaluationError("arithmetic: float overflow")
            self._attach_frames(err, e.__traceback__)
            raise err from None
        except RecursionError as e:
            err = BudgetExceeded("depth", depth, "a goal nested too deeply for Python")
            self._attach_frames(err, e.__traceback__)
            raise err from None
        finally:
            self.steps = self.ns["STEPS"]
            while len(trail) > mark:
                trail.pop().val = None
            sys.setrecursionlimit(saved_limit)

    def _attach_frames(self, error: EngineError, tb: Any) -> None:
        """Read the predicate chain off a traceback through the generated code: each
        frame's function names its predicate, its line the clause, its locals the call.
        """
        found = []
        while tb is not None:
            code = tb.tb_frame.f_code
            name = code.co_name
            if name not in self._functions:
                name = name.rsplit("_c", 1)[0]  # a clause function of a table: p17_c3
            if name in self._functions and code.co_filename.startswith("<posplan "):
                found.append((name, tb.tb_frame, tb.tb_lineno))
            tb = tb.tb_next
        found.reverse()  # innermost first; only the frames shown are read (resolving the
        frames: list[Frame] = []  # arguments of thousands of frames would take long)
        for name, frame, line in found[:KEPT_FRAMES]:
            key, by_id = self._functions[name]
            arity = int(key.rsplit("/", 1)[1]) if "/" in key else 0
            local = frame.f_locals
            try:
                args = tuple(resolve(local[f"a{i}"]) for i in range(arity) if f"a{i}" in local)
            except CyclicTermError:
                args = ()
            clause = self._clause_at(frame.f_code.co_filename, line, by_id)
            frames.append(Frame(key, clause, args))
        error.frames = frames
        error.dropped = max(0, len(found) - KEPT_FRAMES)

    def _clause_at(self, filename: str, line: int, by_id: dict[int, Clause]) -> Clause | None:
        starts = self._lines.get(filename, [])
        i = bisect.bisect_right(starts, (line, 1 << 62)) - 1
        return by_id.get(starts[i][1]) if i >= 0 else None

    def solve_text(self, goal: str, limit: int | None = None) -> Iterator[dict[str, str]]:
        """Solutions of a goal written in Prolog syntax, each a dict from variable name
        to its value written as a Prolog term.
        """
        compiled = compile_goal(self.program, goal)
        if limit is not None and limit <= 0:
            return
        count = 0
        for values in self.solve(compiled):
            yield answer_texts(compiled.clause, values)
            count += 1
            if limit is not None and count >= limit:
                return  # before asking for one more solution, which may not end well


def _arity(clauses: list[Clause]) -> int:
    head = clauses[0].head if clauses else None
    return len(head.args) if isinstance(head, Struct) else 0


def values_of(values: Sequence[RTerm]) -> list[Term]:
    """Resolved copies of a solution's values (unbound variables numbered in order)."""
    names: dict[int, Var] = {}
    return [resolve(v, names) for v in values]
