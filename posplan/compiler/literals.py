"""Pass 2: classifying body literals and checking the names they use (paper §2.3, Table 6).

Each literal becomes a :class:`~posplan.compiler.program.Literal` of one kind: ``query``
(``?G``, asked of the world), ``goal`` (reduced by rules), ``condition`` (``holdat``),
``action`` (``happen`` of a declared primitive), ``ordering`` (a comparison of time points),
``constraint`` (a goal no rule reduces, handed to a solver) or ``builtin`` (Prolog's
unification and arithmetic). Unknown names and wrong arities are errors with a suggestion.
"""

from __future__ import annotations

from posplan.compiler.lower import ClauseScope, walk
from posplan.compiler.program import Literal
from posplan.compiler.reporter import Reporter
from posplan.compiler.symbols import BUILTINS, SymbolTable, arities_of
from posplan.compiler.terms import Struct
from posplan.dsl import ast
from posplan.errors import did_you_mean

ORDERING_OPS = frozenset({"<", "=<", ">", ">=", "=", "=:="})


def indicator_of(term: ast.Term) -> str | None:
    if isinstance(term, ast.Atom):
        return f"{term.name}/0"
    if isinstance(term, ast.Compound):
        return f"{term.functor}/{len(term.args)}"
    return None


def head_key(head: ast.Term) -> str:
    """:func:`~posplan.compiler.program.goal_key` of a head, read off the AST (pass 1 needs
    only the key, not the lowered head).
    """
    if isinstance(head, ast.Compound) and head.functor == "achieve" and len(head.args) == 3:
        inner = indicator_of(head.args[1])
        if inner is not None:
            return f"achieve:{inner}"
    return indicator_of(head) or f"{head}/0"


def interval_vars(term: ast.Term) -> list[ast.Var]:
    """The variables of an interval ``[T1, T2]`` or a time point ``T``."""
    if isinstance(term, ast.ListTerm):
        return [t for t in term.items if isinstance(t, ast.Var)]
    return [term] if isinstance(term, ast.Var) else []


def time_variables(literals: list[ast.Literal], head: ast.Term | None) -> set[str]:
    """Names of variables used as time points: in the intervals of ``achieve`` and
    ``happen`` and the time of ``holdat``, anywhere in the clause's head, calls and queries.
    """
    terms = [head] if head is not None else []
    terms.extend(lit.term for lit in literals if isinstance(lit, (ast.Call, ast.Query)))
    return time_variables_in([n for term in terms for n in walk(term)])


def time_variables_in(nodes: list[ast.Term]) -> set[str]:
    """:func:`time_variables` over subterms already collected by ``walk``."""
    out: set[str] = set()
    for t in nodes:
        if isinstance(t, ast.Compound):
            if t.functor in ("achieve", "happen") and len(t.args) in (2, 3):
                out.update(v.name for v in interval_vars(t.args[-1]))
            elif t.functor == "holdat" and len(t.args) == 2:
                out.update(v.name for v in interval_vars(t.args[1]))
    out.discard("_")
    return out


class BodyCompiler:
    """Compiles the body literals of clauses against one symbol table."""

    def __init__(self, table: SymbolTable, rep: Reporter) -> None:
        self.table = table
        self.rep = rep
        self._callable = table.callable()
        self._fluents = table.fluents()
        self._achievable = table.achievable()
        self.aux_clauses: list[tuple[ast.Atom | ast.Compound, tuple[ast.Literal, ...]]] = []
        self._aux_count = 0
        # Set while compiling a clause whose parts were checked in one pass beforehand.
        self.parts_checked = False
        self._known_names = {
            k.rsplit("/", 1)[0].split(":")[-1]
            for k in self._callable | self._fluents | self._achievable
        }
        self._known_names |= {k.rsplit("/", 1)[0] for k in table.primitives}
        self._known_names |= {sig.name for sig in table.signatures.values()}
        self._hints: dict[str, str | None] = {}

    def misspelling_hint(self, name: str) -> str | None:
        """A "did you mean" for a name nothing declares that is close to a plug-in's name.

        None for a known name or one far from all of them; remembered per name.
        """
        if name in self._known_names:
            return None
        if name not in self._hints:
            plugin_names = {s.name for s in self.table.signatures.values()}
            self._hints[name] = did_you_mean(name, plugin_names)
        return self._hints[name]

    # --- name checks ---------------------------------------------------------------------

    def _unknown(self, what: str, ind: str, span: ast.Span, known: set[str]) -> None:
        name = ind.rsplit("/", 1)[0]
        others = arities_of(name, known)
        if others:
            self.rep.error(
                "wrong-arity",
                f"{what} `{ind}` is not known; `{name}` is known with "
                + " and ".join(_arguments(int(o.rsplit("/", 1)[1])) for o in others),
                span,
                hint=f"check the number of arguments of `{name}`",
            )
            return
        names = {k.rsplit("/", 1)[0] for k in known}
        self.rep.error(
            "unknown-predicate" if what == "predicate" else f"unknown-{what.split()[0]}",
            f"unknown {what} `{ind}`",
            span,
            hint=did_you_mean(name, names)
            or "define it with a rule, or declare it (see docs/language.md)",
        )

    def _check_callable(self, term: ast.Term, span: ast.Span) -> str | None:
        if isinstance(term, ast.Var):
            self.rep.error(
                "variable-goal",
                f"the variable `{term.name}` cannot be called as a goal",
                span,
                hint="posplan's Horn subset has no call/1; name the predicate",
            )
            return None
        ind = indicator_of(term)
        if ind is None:
            what = "a part path" if isinstance(term, ast.PartPath) else "a number, string or list"
            self.rep.error("not-callable", f"{what} is not a goal", span)
            return None
        if ind.startswith("$"):
            self.rep.error(
                "reserved-name",
                f"`{ind}`: names that begin with `$` are posplan's own",
                span,
                hint="give the predicate a name without `$`",
            )
            return None
        return ind

    def check_parts(self, term: ast.Term) -> None:
        if self.table.parts and not self.parts_checked:
            self.check_part_nodes(walk(term))

    def check_part_nodes(self, nodes: list[ast.Term]) -> None:
        """Report part paths naming parts that no ``part`` declaration knows."""
        if not self.table.parts:
            return
        for t in nodes:
            if isinstance(t, ast.PartPath) and isinstance(t.part, ast.Atom):
                if t.part.name not in self.table.parts:
                    self.rep.error(
                        "unknown-part",
                        f"unknown body part `{t.part.name}`",
                        t.part.span,
                        hint=did_you_mean(t.part.name, self.table.parts)
                        or f"declare it with `part {t.part.name}.`",
                    )

    # --- classification ------------------------------------------------------------------

    def literal(self, lit: ast.Literal, scope: ClauseScope, times: set[str]) -> Literal | None:
        """Classify and check one literal; None when it is in error (already reported)."""
        origin = self.rep.origin(lit.span)
        if isinstance(lit, ast.Comparison):
            self.check_parts(lit.left)
            self.check_parts(lit.right)
            kind = "builtin"
            if lit.op in ORDERING_OPS:
                names = {
                    t.name
                    for side in (lit.left, lit.right)
                    for t in walk(side)
                    if isinstance(t, ast.Var)
                }
                if names and names <= times:
                    kind = "ordering"
            term = Struct(lit.op, (scope.term(lit.left), scope.term(lit.right)))
            return Literal(kind, term, False, origin)
        if isinstance(lit, ast.Query):
            return self._query(lit, scope, origin)
        if isinstance(lit, ast.Property):
            self.rep.error(
                "misplaced-property",
                f"`{lit.key} ...` belongs in a primitive's declaration, not here",
                lit.span,
            )
            return None
        return self._call(lit.term, lit.span, scope, origin)

    def _query(self, lit: ast.Query, scope: ClauseScope, origin) -> Literal | None:
        term = lit.term
        self.check_parts(term)
        if isinstance(term, ast.Compound) and term.functor == "not" and len(term.args) == 1:
            if lit.negated:
                # `\+ not(G)` is Prolog's `\+ \+ G`: a test that binds nothing, so not
                # the query `?G`; an auxiliary clause holds the inner negation.
                return self._auxiliary(lit, [term], scope, origin)
            # `?not(G)` reads as `?not G`.
            inner = ast.Query(term.args[0], negated=True, span=lit.span)
            return self._query(inner, scope, origin)
        if isinstance(term, ast.Compound) and term.functor == "," and len(term.args) == 2:
            return self._conjunction(lit, scope, origin)
        ind = self._check_callable(term, lit.span)
        if ind is None:
            return None
        if ind == "holdat/2":
            self._check_fluent(term.args[0], lit.span)
            return Literal("query", scope.term(term), lit.negated, origin)
        if ind in BUILTINS:
            return Literal("builtin", scope.term(term), lit.negated, origin)
        sig = self.table.signature(ind)
        if ind not in self._callable and ind not in self._fluents:
            self._unknown("predicate", ind, lit.span, self._callable | self._fluents)
            return None
        if lit.negated and (sig is None or sig.kind != "relation"):
            kind = "goal"
        else:
            kind = "query"
        return Literal(kind, scope.term(term), lit.negated, origin)

    def _conjunction(self, lit: ast.Query, scope: ClauseScope, origin) -> Literal:
        """``\\+ (A, B)`` becomes ``\\+ '$negN'(Vars)`` with the clause
        ``'$negN'(Vars) :- A, B.``, as a Prolog compiler would do it (and ``?(A, B)`` the
        same call, not negated).
        """
        conj: list[ast.Term] = []
        t = lit.term
        while isinstance(t, ast.Compound) and t.functor == "," and len(t.args) == 2:
            conj.append(t.args[0])
            t = t.args[1]
        conj.append(t)
        return self._auxiliary(lit, conj, scope, origin)

    def _auxiliary(
        self, lit: ast.Query, conj: list[ast.Term], scope: ClauseScope, origin
    ) -> Literal:
        """A call of a new clause ``'$negN'(Vars) :- conj``, negated as ``lit`` is."""
        names = list(
            dict.fromkeys(
                v.name for c in conj for v in walk(c) if isinstance(v, ast.Var) and v.name != "_"
            )
        )
        self._aux_count += 1
        name = f"$neg{self._aux_count}"
        head: ast.Atom | ast.Compound = ast.Atom(name, lit.span)
        if names:
            head = ast.Compound(name, tuple(ast.Var(n, lit.span) for n in names), span=lit.span)
        body = tuple(_as_literal(c) for c in conj)
        self.aux_clauses.append((head, body))
        self._callable.add(indicator_of(head))
        return Literal("goal", scope.term(head), lit.negated, origin)

    def _call(self, term: ast.Term, span: ast.Span, scope: ClauseScope, origin) -> Literal | None:
        self.check_parts(term)
        ind = self._check_callable(term, span)
        if ind is None:
            return None
        if ind == "achieve/3":
            kind = self._achieve(term, span)
        elif ind == "holdat/2":
            self._check_fluent(term.args[0], span)
            kind = "condition"
        elif ind == "happen/2":
            kind = self._happen(term, span)
        elif ind == "not/1":
            inner = ast.Query(term.args[0], negated=True, span=span)
            return self._query(inner, scope, origin)
        elif ind in BUILTINS:
            kind = "builtin"
        elif self.table.defined_by_clauses(ind) or ind in self.table.deduction_heads:
            kind = "goal"
        elif (sig := self.table.signature(ind)) is not None and sig.kind != "function":
            kind = "query" if sig.kind == "relation" else "constraint"
        elif ind in self._fluents:
            kind = "condition"
        else:
            if ind in self.table.primitives:
                self.rep.error(
                    "primitive-as-goal",
                    f"`{ind}` is a primitive motion; perform it with `happen(...)`",
                    span,
                    hint=f"write happen({term.functor}(...), [T1, T2])",
                )
                return None
            self._unknown("predicate", ind, span, self._callable)
            return None
        if kind is None:
            return None
        return Literal(kind, scope.term(term), False, origin)

    def _achieve(self, term: ast.Compound, span: ast.Span) -> str | None:
        goal = term.args[1]
        ind = indicator_of(goal)
        if ind is None:
            if isinstance(goal, ast.Var):
                return "goal"
            self.rep.error("bad-goal", "the goal of `achieve` must be a term", goal.span)
            return None
        self._check_interval(term.args[2])
        if f"achieve:{ind}" in self.table.heads:
            return "goal"
        if ind in self._achievable:
            return "constraint"
        self._unknown("goal", ind, goal.span, self._achievable)
        return None

    def _happen(self, term: ast.Compound, span: ast.Span) -> str | None:
        action = term.args[0]
        self._check_interval(term.args[1])
        ind = indicator_of(action)
        if ind is None:
            if isinstance(action, ast.Var):
                return "action"
            self.rep.error("bad-action", "`happen` needs a primitive motion", action.span)
            return None
        if ind not in self.table.primitives:
            self._unknown("primitive", ind, action.span, set(self.table.primitives))
            return None
        return "action"

    def _check_fluent(self, fluent: ast.Term, span: ast.Span) -> None:
        ind = indicator_of(fluent)
        if ind is None:
            if not isinstance(fluent, ast.Var):
                self.rep.error("bad-condition", "a condition must be a term", fluent.span)
            return
        if ind not in self._fluents:
            self._unknown("condition", ind, fluent.span, self._fluents)

    def _check_interval(self, interval: ast.Term) -> None:
        if isinstance(interval, ast.Var):
            return
        if isinstance(interval, ast.ListTerm) and len(interval.items) == 2 and not interval.tail:
            return
        self.rep.error(
            "bad-interval",
            "an interval is written `[Start, End]`",
            interval.span,
            hint="give the two time points of the goal or the action, e.g. `[T1, T2]`",
        )


def _arguments(n: int) -> str:
    return "1 argument" if n == 1 else f"{n} arguments"


def _as_literal(term: ast.Term) -> ast.Literal:
    if (
        isinstance(term, ast.Compound)
        and len(term.args) == 2
        and term.functor
        in (
            "=",
            "\\=",
            "==",
            "\\==",
            "is",
            "<",
            "=<",
            ">",
            ">=",
            "=:=",
            "=\\=",
            "@<",
            "@>",
            "@=<",
            "@>=",
        )
    ):
        return ast.Comparison(term.functor, term.args[0], term.args[1], span=term.span)
    return ast.Call(term, span=term.span)
