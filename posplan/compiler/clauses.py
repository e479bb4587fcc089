"""Pass 2 for clauses: lowering, classifying, and the warnings a rule writer wants.

Warnings (DESIGN.md §4): singleton variables; time variables that no interval or ordering
relates to the head's interval; and arguments written in the wrong order where the declared
parameter types show it (the paper writes ``within-horizontal-reach`` one way in Rule 1 and
the other in Rule 2). Such a swap is reordered to the declared order, and said so.
"""

from __future__ import annotations

from collections import Counter

from posplan.compiler.declarations import meta_pairs
from posplan.compiler.literals import (
    BodyCompiler,
    indicator_of,
    interval_vars,
    time_variables_in,
)
from posplan.compiler.lower import ClauseScope, literal_terms, walk
from posplan.compiler.program import Clause, Literal, Origin, goal_key
from posplan.compiler.symbols import BUILTINS, SymbolTable
from posplan.dsl import ast
from posplan.dsl.transform import fast_constructor
from posplan.errors import did_you_mean

RULE_META_KEYS = ("comfort", "tags", "doc")


def evident_type(node: ast.Term, evidence: dict[str, list[tuple[int, str]]], owner: int):
    """The type an argument evidently has: a part path is a ``part``, a number a
    ``number``, a variable the type its other typed occurrences give it (ignoring those in
    the compound ``owner``, the one under suspicion).
    """
    if isinstance(node, ast.PartPath):
        return "part"
    if isinstance(node, ast.Number):
        return "number"
    if isinstance(node, ast.Var):
        types = {t for o, t in evidence.get(node.name, ()) if o != owner}
        return types.pop() if len(types) == 1 else None
    return None


def find_swaps(nodes: list[ast.Term], table: SymbolTable, scope: ClauseScope, body: BodyCompiler):
    """Record in ``scope.swaps`` the argument order of each compound (among the clause's
    subterms ``nodes``) whose arguments are evidently swapped against its declared types,
    and warn about it.
    """
    typed: list[tuple[ast.Compound, tuple]] = []
    evidence: dict[str, list[tuple[int, str]]] = {}
    for t in nodes:
        if isinstance(t, ast.Compound):
            sig = table.signature(f"{t.functor}/{len(t.args)}")
            if sig is None or sum(p.type is not None for p in sig.params) < 2:
                continue
            typed.append((t, sig))
            for arg, param in zip(t.args, sig.params):
                if isinstance(arg, ast.Var) and param.type:
                    evidence.setdefault(arg.name, []).append((id(t), param.type))
    for t, sig in typed:
        have = [evident_type(a, evidence, id(t)) for a in t.args]
        want = [p.type for p in sig.params]
        pairs = [
            (i, j)
            for i in range(len(want))
            for j in range(i + 1, len(want))
            if want[i] != want[j]
            and None not in (want[i], want[j])
            and have[i] == want[j]
            and have[j] == want[i]
        ]
        if not pairs:
            continue
        declared = ", ".join(f"{p.name}: {p.type}" for p in sig.params)
        hint = f"declared as {sig.name}({declared}) at {sig.origin}"
        if len(pairs) > 1:
            # Several exchanges would fit: guessing one could make it worse, so say so only.
            body.rep.warning(
                "swapped-arguments",
                f"the arguments of `{sig.indicator}` do not match their declared types; "
                "left as written",
                t.span,
                hint=hint,
            )
            continue
        ((i, j),) = pairs
        order = list(range(len(want)))
        order[i], order[j] = j, i
        scope.swaps[id(t)] = tuple(order)
        body.rep.warning(
            "swapped-arguments",
            f"the arguments of `{sig.indicator}` look swapped: argument {i + 1} is a {have[i]} "
            f"where a {want[i]} is declared; read as if written in the declared order",
            t.span,
            hint=hint,
        )


def warn_misspelt_functions(nodes: list[ast.Term], table: SymbolTable, body: BodyCompiler):
    """Warn about a compound inside a plug-in's arguments whose name nothing declares but
    which is close to a declared function, relation or constraint: in
    ``maximum(parallel(forward-axis-off(Ag.pelvis), ...))`` that is a typo, since a term that
    no plug-in knows would only be data to the solver. Names far from every declared one are
    left alone (they are data, as in Prolog).
    """
    for t in nodes:
        if not isinstance(t, ast.Compound) or table.signature(f"{t.functor}/{len(t.args)}") is None:
            continue
        for arg in t.args:
            if isinstance(arg, ast.Compound):
                hint = body.misspelling_hint(arg.functor)
                if hint:
                    body.rep.warning(
                        "unknown-function",
                        f"`{arg.functor}/{len(arg.args)}` is not declared",
                        arg.span,
                        hint=hint,
                    )


def warn_singletons(occurrences: list[ast.Var], body: BodyCompiler) -> set[str]:
    counts = Counter(v.name for v in occurrences)
    singles = set()
    for v in occurrences:
        if counts[v.name] == 1 and not v.name.startswith("_"):
            singles.add(v.name)
            body.rep.warning(
                "singleton",
                f"singleton variable `{v.name}`: it occurs only once in this clause",
                v.span,
                hint=f"if that is intended, call it `_{v.name}`",
            )
    return singles


def warn_unrelated_times(
    head_nodes: list[ast.Term],
    literals: list[tuple[ast.Literal, list[ast.Term]]],
    times: set[str],
    singles: set[str],
    body: BodyCompiler,
) -> None:
    """Warn about time variables that no interval or ordering connects to the head's.

    ``head_nodes`` are the head's subterms, ``literals`` each body literal with its own.
    """
    head_times = [
        v.name
        for t in head_nodes
        if isinstance(t, ast.Compound)
        and t.functor in ("achieve", "happen")
        and len(t.args) in (2, 3)
        for v in interval_vars(t.args[-1])
    ]
    if not head_times:
        return
    parent = {name: name for name in times}

    def find(x: str) -> str:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def link(names: list[str]) -> None:
        names = [n for n in names if n in parent]
        for a, b in zip(names, names[1:]):
            parent[find(a)] = find(b)

    first_seen: dict[str, ast.Var] = {}
    for lit, nodes in literals:
        for t in nodes:
            if isinstance(t, ast.Var) and t.name in times:
                first_seen.setdefault(t.name, t)
            if isinstance(t, ast.Compound) and t.functor in ("achieve", "happen", "holdat"):
                link([v.name for v in interval_vars(t.args[-1])])
        if isinstance(lit, ast.Comparison):
            link([t.name for t in nodes if isinstance(t, ast.Var)])
    link(head_times)
    root = find(head_times[0])
    for name in sorted(times):
        if find(name) != root and name not in singles and name in first_seen:
            body.rep.warning(
                "unrelated-time",
                f"time variable `{name}` is not related to the head's interval by any "
                "interval or ordering",
                first_seen[name].span,
                hint=f"order it against the head's times, e.g. `{head_times[0]} =< {name}`",
            )


def rule_meta(clause: ast.Clause, body: BodyCompiler) -> tuple[float, tuple[str, ...]]:
    comfort, tags = 0.0, ()
    for item in clause.meta:
        if item.key == "comfort":
            if isinstance(item.value, ast.Number):
                comfort = float(item.value.value)
            else:
                body.rep.error(
                    "bad-comfort",
                    "`comfort` is a number (lower is preferred)",
                    item.value.span,
                    hint="write e.g. `comfort = 2`; the default is 0",
                )
        elif item.key == "tags":
            if isinstance(item.value, ast.ListTerm) and all(
                isinstance(t, ast.Atom) for t in item.value.items
            ):
                tags = tuple(t.name for t in item.value.items)
            else:
                body.rep.error(
                    "bad-tags", "`tags` is a list of words: `tags = [bending]`", item.value.span
                )
        elif item.key not in RULE_META_KEYS:
            # Free-form metadata is kept; only a near miss of a known key is worth a word.
            hint = did_you_mean(item.key, RULE_META_KEYS)
            if hint:
                body.rep.warning(
                    "unknown-meta", f"unknown rule property `{item.key}`", item.span, hint=hint
                )
    return comfort, tags


def compile_clause(
    clause: ast.Clause,
    clause_id: int,
    table: SymbolTable,
    body: BodyCompiler,
    style: str | None = None,
) -> Clause | None:
    """Compile one clause; None if it has errors (they are reported)."""
    rep = body.rep
    head_ind = indicator_of(clause.head)
    if head_ind in BUILTINS or head_ind in ("holdat/2", "happen/2"):
        rep.error(
            "redefined-builtin",
            f"`{head_ind}` is built in and cannot be redefined",
            clause.head.span,
            hint="give your predicate another name",
        )
        return None
    if head_ind.startswith("$") and style != "auxiliary":
        rep.error(
            "reserved-name",
            f"`{head_ind}`: names that begin with `$` are posplan's own",
            clause.head.span,
            hint="give the predicate a name without `$`",
        )
        return None
    # One walk over the clause's terms serves every check below.
    head_nodes = walk(clause.head)
    if not clause.body and not clause.meta and _plain_fact(head_nodes, table):
        return _fact(clause, clause_id, head_nodes, body, style)
    per_literal = [(lit, [n for t in literal_terms(lit) for n in walk(t)]) for lit in clause.body]
    all_nodes = head_nodes + [n for _, nodes in per_literal for n in nodes]
    scope = ClauseScope()
    find_swaps(all_nodes, table, scope, body)
    body.check_part_nodes(all_nodes)
    warn_misspelt_functions(all_nodes, table, body)
    head = scope.term(clause.head)
    times = time_variables_in(
        head_nodes
        + [n for lit, nodes in per_literal if isinstance(lit, (ast.Call, ast.Query)) for n in nodes]
    )
    literals: list[Literal] = []
    ok = True
    body.parts_checked = True
    try:
        for lit in clause.body:
            compiled = body.literal(lit, scope, times)
            if compiled is None:
                ok = False
            else:
                literals.append(compiled)
    finally:
        body.parts_checked = False
    singles = warn_singletons([n for n in all_nodes if isinstance(n, ast.Var)], body)
    warn_unrelated_times(head_nodes, per_literal, times, singles, body)
    comfort, tags = rule_meta(clause, body)
    if not ok:
        return None
    pure = all(lit.kind in ("goal", "builtin") for lit in literals) and not any(
        isinstance(t, ast.PartPath) for t in head_nodes
    )
    return Clause(
        id=clause_id,
        key=goal_key(head),
        head=head,
        body=tuple(literals),
        var_names=tuple(scope.names),
        style=style or clause.style,
        name=clause.name,
        comfort=comfort,
        tags=tags,
        meta=meta_pairs(clause.meta, scope),
        origin=rep.origin(clause.span),
        pure=pure,
    )


_Clause = fast_constructor(Clause)
_Origin = fast_constructor(Origin)

#: Compounds that make a time variable (and so a check that a fact may need).
_TIMED = frozenset({"achieve", "happen", "holdat"})


def _plain_fact(nodes: list[ast.Term], table: SymbolTable) -> bool:
    """Whether a fact whose head has subterms ``nodes`` needs no check but singletons: no
    part path, no compound that a declaration types or that makes time variables. Most
    facts are such (a table of 200,000 parts), and skip the general checks, which would find
    nothing to say.
    """
    signatures = table.signatures
    for t in nodes:
        cls = t.__class__
        if cls is ast.Compound:
            if t.functor in _TIMED or f"{t.functor}/{len(t.args)}" in signatures:
                return False
        elif cls is ast.PartPath or cls not in _PLAIN_NODES:
            return False
    return True


_PLAIN_NODES = frozenset({ast.Var, ast.Atom, ast.Number, ast.String, ast.Compound, ast.ListTerm})


def _fact(
    clause: ast.Clause,
    clause_id: int,
    head_nodes: list[ast.Term],
    body: BodyCompiler,
    style: str | None,
) -> Clause:
    """What the general path of :func:`compile_clause` makes of a plain fact."""
    scope = ClauseScope()
    head = scope.term(clause.head)
    if scope.names:
        warn_singletons([n for n in head_nodes if n.__class__ is ast.Var], body)
    span = clause.span
    origin = _Origin(body.rep.source.path, span.line, span.column)
    # Positional, in the order of Clause's fields: id, key, head, body, var_names, style,
    # name, comfort, tags, meta, origin, pure.
    names = tuple(scope.names)
    kind = style or clause.style
    return _Clause(
        clause_id, goal_key(head), head, (), names, kind, clause.name, 0.0, (), (), origin, True
    )
