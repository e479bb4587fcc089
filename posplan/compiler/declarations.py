"""Pass 1 of the compiler: reading declarations and clause heads into the symbol table.

The declaration forms (docs/language.md) are ``part``, ``relation``, ``constraint``,
``function``, ``primitive``, ``deduction``, ``profile`` and ``task``; ``import`` and
``no prelude`` are handled by the loader. Bodies that need the whole table (effect
conditions, task expansions, profile targets) are compiled in pass 2.
"""

from __future__ import annotations

import re

from posplan.compiler.literals import head_key
from posplan.compiler.lower import ClauseScope
from posplan.compiler.program import Param, Signature
from posplan.compiler.reporter import Reporter
from posplan.compiler.symbols import PrimitiveInfo, SymbolTable
from posplan.compiler.terms import Term
from posplan.dsl import ast
from posplan.errors import did_you_mean
from posplan.plugins import PARAM_TYPES, PLUGIN_KINDS

_MODES = {"-": "out", "+": "in"}


def read_params(subject: ast.Term, rep: Reporter) -> tuple[Param, ...] | None:
    """The parameters of a declared signature: ``name(X, -Out: position, In: part)``."""
    if isinstance(subject, ast.Atom):
        return ()
    if not isinstance(subject, ast.Compound):
        rep.error(
            "bad-signature",
            "expected a signature such as `within-view-of(Position: position, Viewer: part)`",
            subject.span,
        )
        return None
    params: list[Param] = []
    for arg in subject.args:
        type_name = None
        if isinstance(arg, ast.Typed):
            if not isinstance(arg.type, ast.Atom):
                rep.error("bad-type", "a parameter type is a word such as `position`", arg.span)
                return None
            type_name = arg.type.name
            if type_name not in PARAM_TYPES:
                rep.error(
                    "unknown-type",
                    f"unknown parameter type `{type_name}`",
                    arg.type.span,
                    hint=did_you_mean(type_name, PARAM_TYPES)
                    or "known types: " + ", ".join(PARAM_TYPES),
                )
                return None
            arg = arg.term
        mode = "any"
        if isinstance(arg, ast.Compound) and arg.functor in _MODES and len(arg.args) == 1:
            mode = _MODES[arg.functor]
            arg = arg.args[0]
        if not isinstance(arg, ast.Var):
            rep.error(
                "bad-signature",
                "each parameter is a variable, optionally with a mode and a type: "
                "`-Position: position`",
                arg.span,
            )
            return None
        if arg.name != "_" and any(p.name == arg.name for p in params):
            rep.error(
                "duplicate-parameter",
                f"the parameter `{arg.name}` is named twice",
                arg.span,
                hint="give each parameter its own name",
            )
            return None
        params.append(Param(arg.name, type_name, mode))
    return tuple(params)


def meta_pairs(
    meta: tuple[ast.MetaItem, ...], scope: ClauseScope | None = None
) -> tuple[tuple[str, Term], ...]:
    """Metadata as ``(key, term)`` pairs; variables are numbered in ``scope`` when the
    metadata refers to the variables of a clause or a primitive (``part = Part``).
    """
    scope = scope if scope is not None else ClauseScope()
    return tuple((m.key, scope.term(m.value)) for m in meta)


def _name(subject: ast.Term) -> str | None:
    if isinstance(subject, ast.Atom):
        return subject.name
    if isinstance(subject, ast.Compound):
        return subject.functor
    return None


def declare_signature(decl: ast.Declaration, table: SymbolTable, rep: Reporter) -> None:
    name = _name(decl.subject)
    params = read_params(decl.subject, rep)
    if name is None or params is None:
        return
    sig = Signature(decl.keyword, name, params, meta_pairs(decl.meta), rep.origin(decl.span))
    earlier = table.signatures.get(sig.indicator)
    if earlier is not None and (earlier.kind, earlier.params) != (sig.kind, sig.params):
        rep.error(
            "conflicting-declaration",
            f"`{sig.indicator}` is already declared as a {earlier.kind} at {earlier.origin} "
            "with other parameters",
            decl.subject.span,
        )
        return
    if earlier is None:
        table.signatures[sig.indicator] = sig


def declare_primitive(decl: ast.Declaration, table: SymbolTable, rep: Reporter) -> None:
    name = _name(decl.subject)
    params = read_params(decl.subject, rep)
    if name is None or params is None:
        return
    info = PrimitiveInfo(name, params, rep.origin(decl.span))
    for lit in decl.body:
        if isinstance(lit, ast.Property) and lit.key in ("initiates", "terminates"):
            fluent = lit.value
            if isinstance(fluent, ast.Atom):
                info.fluents.add(f"{fluent.name}/0")
            elif isinstance(fluent, ast.Compound):
                info.fluents.add(f"{fluent.functor}/{len(fluent.args)}")
    indicator = f"{name}/{len(params)}"
    earlier = table.primitives.get(indicator)
    if earlier is not None and earlier.origin != info.origin:
        rep.error(
            "duplicate-primitive",
            f"primitive `{indicator}` is already declared at {earlier.origin}",
            decl.subject.span,
        )
        return
    table.primitives[indicator] = info


def declare_clause(clause: ast.Clause, table: SymbolTable, rep: Reporter) -> None:
    key = head_key(clause.head)
    table.heads.setdefault(key, rep.origin(clause.span))
    if clause.name is not None:
        earlier = table.rule_names.get(clause.name)
        if earlier is not None:
            rep.error(
                "duplicate-rule",
                f"a rule named `{clause.name}` is already defined at {_where(earlier, rep)}",
                _rule_name_span(clause, rep),
                hint="give each rule its own name; profiles and explanations refer to it",
            )
        else:
            table.rule_names[clause.name] = rep.origin(clause.span)
    for item in clause.meta:
        if item.key == "tags" and isinstance(item.value, ast.ListTerm):
            table.tags.update(t.name for t in item.value.items if isinstance(t, ast.Atom))


def _where(origin, rep: Reporter) -> str:
    """An earlier place: ``line:col`` in the file being read, ``file:line:col`` elsewhere."""
    if origin.path == rep.source.path:
        return f"{origin.line}:{origin.column}"
    return str(origin)


def _rule_name_span(clause: ast.Clause, rep: Reporter) -> ast.Span:
    """The span of the name in ``rule name ...``, found in the text (the AST keeps only the
    clause's span); the whole clause when the name is not on the keyword's line.
    """
    line = rep.source.line(clause.span.line)
    found = re.compile(r"rule\s+(" + re.escape(clause.name or "") + r")\b").match(
        line, clause.span.column - 1
    )
    if found is None:
        return clause.span
    start = found.start(1) + 1
    return ast.Span(clause.span.line, start, clause.span.line, start + len(found.group(1)))


_BODILESS = (*PLUGIN_KINDS, "part", "import", "no")


def _check_shape(item: ast.Clause | ast.Declaration, rep: Reporter) -> None:
    """What the grammar lets through but no declaration means: a body where none belongs,
    a metadata key given twice.
    """
    seen: set[str] = set()
    for m in item.meta:
        if m.key in seen:
            rep.error("duplicate-meta", f"`{m.key}` is given twice", m.span, hint="keep one value")
        seen.add(m.key)
    if isinstance(item, ast.Declaration) and item.keyword in _BODILESS and item.body:
        rep.error(
            "unexpected-body",
            f"a `{item.keyword}` declaration has no body",
            item.body[0].span,
            hint="end the declaration before the `:`",
        )


def declare(item: ast.Item, table: SymbolTable, rep: Reporter) -> None:
    """Enter one item's names into ``table`` (pass 1)."""
    if isinstance(item, ast.Clause):
        _check_shape(item, rep)
        declare_clause(item, table, rep)
        return
    if isinstance(item, ast.Directive):
        _declare_directive(item, table, rep)
        return
    _check_shape(item, rep)
    kw = item.keyword
    if kw in PLUGIN_KINDS:
        declare_signature(item, table, rep)
    elif kw == "primitive":
        declare_primitive(item, table, rep)
    elif kw == "part":
        if not isinstance(item.subject, ast.Atom):
            rep.error(
                "bad-part",
                "a part declaration names one part: `part left_hand.`",
                item.subject.span,
            )
            return
        table.parts.setdefault(item.subject.name, meta_pairs(item.meta))
        table.part_origins.setdefault(item.subject.name, rep.origin(item.span))
    elif kw == "deduction":
        if not isinstance(item.subject, ast.Atom) or item.head is None:
            rep.error(
                "bad-deduction",
                "a deduction rule reads `deduction name: conditions => condition.`",
                item.span,
            )
            return
        key = head_key(item.head)
        table.deduction_heads.setdefault(key, rep.origin(item.span))
    elif kw == "profile":
        if not isinstance(item.subject, ast.Atom):
            rep.error(
                "bad-profile",
                "a profile is named by a word: `profile weak-waist: ...`",
                item.subject.span,
            )
            return
        if item.subject.name in table.profiles:
            rep.error(
                "duplicate-profile",
                f"profile `{item.subject.name}` is already defined at "
                f"{table.profiles[item.subject.name]}",
                item.subject.span,
            )
            return
        table.profiles[item.subject.name] = rep.origin(item.span)
    elif kw == "task":
        name = _name(item.subject)
        if name is None or not item.body or item.head is not None:
            rep.error(
                "bad-task",
                "a task reads `task name(Params): literals.`, e.g. "
                "`task look-at(Ag, Obj): achieve(Ag, looked-at(Ag, Obj), [T0, T1]).`",
                item.span,
            )
            return
        arity = len(item.subject.args) if isinstance(item.subject, ast.Compound) else 0
        table.tasks.setdefault(f"{name}/{arity}", rep.origin(item.span))


def _declare_directive(item: ast.Directive, table: SymbolTable, rep: Reporter) -> None:
    for lit in item.body:
        term = lit.term if isinstance(lit, ast.Call) else None
        if (
            isinstance(term, ast.Compound)
            and term.functor in ("dynamic", "discontiguous")
            and term.args
        ):
            for ind in _indicators(term.args):
                if ind is None:
                    rep.error("bad-directive", "expected `name/arity`", term.span)
                elif term.functor == "dynamic":
                    table.dynamic.add(ind)
            continue
        rep.error(
            "unsupported-directive",
            "only the directives `:- dynamic name/arity.` and `:- discontiguous name/arity.` "
            "are understood",
            lit.span,
            hint="posplan loads pure Horn clauses; other directives would run code",
        )


def _indicators(args: tuple[ast.Term, ...]):
    for arg in args:
        if isinstance(arg, ast.Compound) and arg.functor == "," and len(arg.args) == 2:
            yield from _indicators(arg.args)
        elif isinstance(arg, ast.ListTerm):
            yield from _indicators(arg.items)
        elif (
            isinstance(arg, ast.Compound)
            and arg.functor == "/"
            and isinstance(arg.args[0], ast.Atom)
            and isinstance(arg.args[1], ast.Number)
            and isinstance(arg.args[1].value, int)
        ):
            yield f"{arg.args[0].name}/{arg.args[1].value}"
        else:
            yield None
