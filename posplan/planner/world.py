"""The planner's simulated world (paper §3.1, Table 6: *World*, "initialized to the initial
world" and changed by the effects of the actions the plan adds).

The world holds ground fluents, base ones (the initial state, then what actions initiate)
and derived ones (what the deduction rules conclude from them), and answers the relations
that Python plug-ins implement (:mod:`posplan.plugins`: the spatial relations of Table 5
come with the scene). Every change is logged, so the planner can return to a
:meth:`World.mark` when it backtracks.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

from posplan.compiler.lower import ClauseScope
from posplan.compiler.terms import Struct, Term
from posplan.dsl import ast
from posplan.dsl.parser import parse_text
from posplan.errors import UsageError
from posplan.planner.runtime import Ref, build, resolve
from posplan.plugins import PluginSpec, plugins


def fact_key(t: Any) -> str:
    """``name/arity`` of a run-time term (the world's index key)."""
    while type(t) is Ref and t.val is not None:
        t = t.val
    if type(t) is tuple:
        return f"{t[0]}/{len(t) - 1}"
    return f"{t}/0"


class World:
    """Ground fluents and plug-in relations, with an undo log.

    ``facts`` are compiled ground terms (``holding(ag, right_hand, block)``); ``relations``
    maps ``name/arity`` to a plug-in spec whose implementation answers it (by default, every
    relation registered in :data:`posplan.plugins.plugins` with an implementation).
    """

    def __init__(
        self,
        facts: Iterable[Term] = (),
        relations: dict[str, PluginSpec] | None = None,
    ) -> None:
        self._base: dict[str, dict[Any, None]] = {}
        self._derived: dict[str, dict[Any, None]] = {}
        self._log: list[tuple[str, Any]] = []
        if relations is None:
            relations = {}
            for key, spec in plugins.items():
                if spec.kind == "relation" and spec.implementation is not None:
                    relations[key] = spec
        self.relations = relations
        for fact in facts:
            self.add(build(fact, []))
        self._log.clear()  # the initial state is not undone

    @classmethod
    def from_text(cls, text: str, path: str = "<world>", **options: Any) -> World:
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

    def add(self, fact: Any, derived: bool = False) -> bool:
        """Add a ground run-time fact; False if it was already there."""
        table = (self._derived if derived else self._base).setdefault(fact_key(fact), {})
        if fact in table:
            return False
        table[fact] = None
        self._log.append(("+d" if derived else "+", fact))
        return True

    def remove(self, fact: Any) -> bool:
        """Remove a ground base fact; False if it was not there."""
        table = self._base.get(fact_key(fact))
        if table is None or fact not in table:
            return False
        del table[fact]
        self._log.append(("-", fact))
        return True

    def clear_derived(self) -> None:
        for table in self._derived.values():
            for fact in list(table):
                del table[fact]
                self._log.append(("-d", fact))

    def mark(self) -> int:
        return len(self._log)

    def undo(self, mark: int) -> None:
        log = self._log
        while len(log) > mark:
            op, fact = log.pop()
            key = fact_key(fact)
            if op == "+":
                del self._base[key][fact]
            elif op == "+d":
                del self._derived[key][fact]
            elif op == "-":
                self._base.setdefault(key, {})[fact] = None
            else:
                self._derived.setdefault(key, {})[fact] = None

    # --- questions ---------------------------------------------------------------------

    def facts(self, key: str) -> list[Any]:
        """The facts (base, then derived) with indicator ``key``, as a list: the caller may
        change the world while it goes through them.
        """
        return [*self._base.get(key, ()), *self._derived.get(key, ())]

    def base_facts(self, key: str) -> list[Any]:
        return list(self._base.get(key, ()))

    def all_facts(self) -> list[Term]:
        """Every fact as a compiled term, base then derived (for reports)."""
        out: list[Term] = []
        for tables in (self._base, self._derived):
            for table in tables.values():
                out.extend(resolve(f) for f in table)
        return out

    def answers(self, spec: PluginSpec, args: tuple) -> Iterator[tuple[Term, ...]]:
        """What a plug-in relation answers for run-time ``args``: each answer is a tuple of
        argument values to unify with ``args`` (a True answer is ``args`` themselves).
        """
        names: dict[int, Any] = {}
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

    def describe(self) -> str:
        return ", ".join(str(Struct("w", (f,))) for f in self.all_facts())
