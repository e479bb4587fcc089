"""The planner's simulated world (paper §3.1, Table 6: *World*, "initialized to the initial
world" and changed by the effects of the actions the plan adds).

The world holds ground fluents (the initial state, then what actions initiate and what the
deduction rules conclude from their effects, each with the time point of the action that
made it true) and answers the relations that Python plug-ins implement
(:mod:`posplan.plugins`: the spatial relations of Table 5 come with the scene). Every
change is logged, so the planner can return to a :meth:`SimulatedWorld.mark` when it backtracks.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

from posplan.compiler.lower import ClauseScope
from posplan.compiler.terms import Term, Var
from posplan.dsl import ast
from posplan.dsl.parser import parse_text
from posplan.engine.runtime import Ref, RTerm, build, resolve
from posplan.errors import UsageError
from posplan.plugins import PluginSpec, plugins


def fact_key(t: RTerm) -> str:
    """``name/arity`` of a run-time term (the world's index key)."""
    while type(t) is Ref and t.val is not None:
        t = t.val
    if type(t) is tuple:
        return f"{t[0]}/{len(t) - 1}"
    return f"{t}/0"


class SimulatedWorld:
    """Ground fluents and plug-in relations, with an undo log.

    ``facts`` are compiled ground terms (``holding(ag, right_hand, block)``); ``relations``
    maps ``name/arity`` to a plug-in spec whose implementation answers it (by default, every
    relation registered in :data:`posplan.plugins.plugins` with an implementation);
    ``environment`` is what the spatial relations of Table 5 look at.
    """

    def __init__(
        self,
        facts: Iterable[Term] = (),
        relations: dict[str, PluginSpec] | None = None,
        environment: Any = None,
    ) -> None:
        # indicator -> {fact: the time point of the action that made it true, or None}
        self._facts: dict[str, dict[RTerm, RTerm | None]] = {}
        self._log: list[tuple[str, RTerm, RTerm | None]] = []
        if relations is None:
            relations = {}
            for key, spec in plugins.items():
                if spec.kind == "relation" and spec.implementation is not None:
                    relations[key] = spec
        self.relations = relations
        #: The scene and the agent the spatial relations look at
        #: (:class:`posplan.world.environment.Environment`), None when planning without one.
        self.environment = environment
        for fact in facts:
            self.add(build(fact, []))
        self._log.clear()  # the initial state is not undone

    @classmethod
    def from_text(cls, text: str, path: str = "<world>", **options: Any) -> SimulatedWorld:
        """A world whose facts are written as Prolog facts: ``on(a, b). clear(a).``"""
        rule_file = parse_text(text, path)
        facts: list[Term] = []
        for item in rule_file.items:
            if not isinstance(item, ast.Clause) or item.body:
                raise UsageError(f"{path}: a world file holds facts only (`on(a, b).`)")
            scope = ClauseScope()
            term = scope.term(item.head)
            if scope.names:
                raise UsageError(f"{path}: the fact `{item.head}` has variables; facts are ground")
            facts.append(term)
        return cls(facts, **options)

    # --- changes (logged for backtracking) ---------------------------------------------

    def add(self, fact: RTerm, producer: RTerm | None = None) -> bool:
        """Add a ground run-time fact, made true by the action ending at time point
        ``producer`` (None: true from the start); False if it was already there.
        """
        table = self._facts.setdefault(fact_key(fact), {})
        if fact in table:
            return False
        table[fact] = producer
        self._log.append(("+", fact, None))
        return True

    def remove(self, fact: RTerm) -> bool:
        """Remove a ground fact; False if it was not there."""
        table = self._facts.get(fact_key(fact))
        if table is None or fact not in table:
            return False
        producer = table.pop(fact)
        self._log.append(("-", fact, producer))
        return True

    def mark(self) -> int:
        return len(self._log)

    def undo(self, mark: int) -> None:
        log = self._log
        while len(log) > mark:
            op, fact, producer = log.pop()
            if op == "+":
                del self._facts[fact_key(fact)][fact]
            else:
                self._facts.setdefault(fact_key(fact), {})[fact] = producer

    # --- questions ---------------------------------------------------------------------

    def facts(self, key: str) -> list[RTerm]:
        """The facts with indicator ``key``, as a list: the caller may change the world
        while it goes through them.
        """
        return list(self._facts.get(key, ()))

    def producer(self, fact: RTerm) -> RTerm | None:
        """The time point at whose action's end ``fact`` became true (None: initially)."""
        return self._facts.get(fact_key(fact), {}).get(fact)

    def all_facts(self) -> list[Term]:
        """Every fact as a compiled term (for reports)."""
        return [resolve(f) for table in self._facts.values() for f in table]

    def answers(
        self, spec: PluginSpec, args: tuple[RTerm | Term, ...]
    ) -> Iterator[tuple[Term, ...]]:
        """What a plug-in relation answers for run-time ``args``: each answer is a tuple of
        argument values to unify with ``args`` (a True answer is ``args`` themselves).
        """
        names: dict[int, Var] = {}
        resolved = tuple(resolve(a, names) for a in args)
        result = spec.implementation(self, *resolved)  # type: ignore[misc]
        if result is True:
            yield resolved
        elif result is False or result is None:
            return
        else:
            for answer in result:
                if len(answer) != len(args):
                    raise UsageError(
                        f"the relation {spec.key} answered {len(answer)} values for "
                        f"{len(args)} arguments"
                    )
                yield tuple(answer)
