"""Pass 2 for declarations with bodies: primitives' effects, deduction rules, profiles and
task goals (paper §2.1, §2.2 rule 6, §4, Table 6 Check-Consistency-of-Plan).
"""

from __future__ import annotations

from posplan.compiler.clauses import compile_clause
from posplan.compiler.declarations import meta_pairs
from posplan.compiler.literals import BodyCompiler, time_variables
from posplan.compiler.lower import ClauseScope
from posplan.compiler.program import Adjustment, Clause, Effect, Primitive, Profile, Task
from posplan.compiler.symbols import SymbolTable
from posplan.dsl import ast
from posplan.errors import did_you_mean

PRIMITIVE_PROPERTIES = ("duration", "part", "pivot", "control", "doc")


def compile_primitive(decl: ast.Declaration, body: BodyCompiler) -> Primitive | None:
    rep = body.rep
    scope = ClauseScope()
    pattern = scope.term(decl.subject)
    if isinstance(decl.subject, ast.Compound):
        # The parameters were read in pass 1; here they are plain variables of the pattern.
        pattern = scope.term(
            ast.Compound(
                decl.subject.functor,
                tuple(a.term if isinstance(a, ast.Typed) else a for a in decl.subject.args),
            )
        )
    for item in decl.meta:
        body.check_parts(item.value)  # `part = Ag.right_hand` names a declared part
        if item.key == "duration" and not (
            isinstance(item.value, (ast.Number, ast.Var)) and _non_negative(item.value)
        ):
            rep.error(
                "bad-duration",
                "`duration` is a number of seconds, at least 0",
                item.value.span,
                hint="write e.g. `duration = 0.5`",
            )
        elif item.key not in PRIMITIVE_PROPERTIES:
            rep.warning(
                "unknown-meta",
                f"unknown primitive property `{item.key}`",
                item.span,
                hint=did_you_mean(item.key, PRIMITIVE_PROPERTIES)
                or "known: " + ", ".join(PRIMITIVE_PROPERTIES),
            )
    effects: list[Effect] = []
    for lit in decl.body:
        if not isinstance(lit, ast.Property) or lit.key not in ("initiates", "terminates"):
            rep.error(
                "bad-effect",
                "a primitive's body lists its effects: `initiates F` or `terminates F`, "
                "each optionally followed by `if` conditions",
                lit.span,
                hint=_effect_hint(lit),
            )
            continue
        times = time_variables(list(lit.conditions), None)
        conds = [body.literal(c, scope, times) for c in lit.conditions]
        if not isinstance(lit.value, (ast.Atom, ast.Compound)):
            rep.error(
                "bad-effect",
                "an effect is a condition term such as `holding(Ag, Obj)`",
                lit.value.span,
            )
            continue
        if None in conds:
            continue
        effects.append(Effect(lit.key, scope.term(lit.value), tuple(conds)))
    return Primitive(
        name=decl.subject.functor if isinstance(decl.subject, ast.Compound) else decl.subject.name,
        pattern=pattern,
        var_names=tuple(scope.names),
        properties=meta_pairs(decl.meta, scope),
        effects=tuple(effects),
        origin=rep.origin(decl.span),
    )


def _effect_hint(lit: ast.Literal) -> str:
    """Suggest the effect the writer probably meant (a bare condition is most often an
    ``initiates`` whose keyword was left out).
    """
    if isinstance(lit, ast.Property):
        return did_you_mean(lit.key, ("initiates", "terminates")) or (
            f"`{lit.key}` is not an effect; write `initiates` or `terminates`"
        )
    if isinstance(lit, ast.Call) and isinstance(lit.term, ast.Compound):
        return f"did you mean `initiates {lit.term.functor}(...)`?"
    if isinstance(lit, ast.Call) and isinstance(lit.term, ast.Atom):
        return f"did you mean `initiates {lit.term.name}`?"
    return "write `initiates F` for what the motion makes true, `terminates F` for what it ends"


def _non_negative(value: ast.Term) -> bool:
    return not isinstance(value, ast.Number) or value.value >= 0


def compile_deduction(
    decl: ast.Declaration, clause_id: int, table: SymbolTable, body: BodyCompiler
) -> Clause | None:
    if not isinstance(decl.subject, ast.Atom):
        return None  # reported in pass 1 (bad-deduction)
    clause = ast.Clause(
        decl.head, decl.body, "deduction", name=decl.subject.name, meta=decl.meta, span=decl.span
    )
    return compile_clause(clause, clause_id, table, body, style="deduction")


def compile_profile(decl: ast.Declaration, table: SymbolTable, body: BodyCompiler) -> Profile:
    rep = body.rep
    adjustments: list[Adjustment] = []
    targets = set(table.rule_names) | table.tags
    for lit in decl.body:
        parsed = _adjustment(lit)
        if parsed is None:
            rep.error(
                "bad-adjustment",
                "a profile changes comfort costs: `rule_or_tag + 2`, `rule_or_tag - 1` "
                "or `rule_or_tag = 5`",
                lit.span,
            )
            continue
        target, op, amount, span = parsed
        if target not in targets:
            rep.error(
                "unknown-target",
                f"no rule is named or tagged `{target}`",
                span,
                hint=did_you_mean(target, targets) or "name a rule, or a tag given in `tags`",
            )
            continue
        adjustments.append(Adjustment(target, op, amount))
    return Profile(
        decl.subject.name, tuple(adjustments), meta_pairs(decl.meta), rep.origin(decl.span)
    )


def _adjustment(lit: ast.Literal):
    if (
        isinstance(lit, ast.Call)
        and isinstance(lit.term, ast.Compound)
        and lit.term.functor in ("+", "-")
        and len(lit.term.args) == 2
    ):
        target, amount = lit.term.args
        op = lit.term.functor
    elif isinstance(lit, ast.Comparison) and lit.op == "=":
        target, amount, op = lit.left, lit.right, "="
    else:
        return None
    if isinstance(target, ast.Atom) and isinstance(amount, ast.Number):
        return target.name, op, float(amount.value), target.span
    return None


def compile_task(decl: ast.Declaration, body: BodyCompiler) -> Task | None:
    if decl.head is not None:
        return None  # reported in pass 1 (bad-task): a task has no `=> head`
    scope = ClauseScope()
    pattern = scope.term(decl.subject)
    times = time_variables(list(decl.body), None)
    literals = [body.literal(lit, scope, times) for lit in decl.body]
    if None in literals:
        return None
    name = decl.subject.functor if isinstance(decl.subject, ast.Compound) else decl.subject.name
    meta = meta_pairs(decl.meta, scope)
    return Task(
        name, pattern, tuple(literals), tuple(scope.names), meta, body.rep.origin(decl.span)
    )
