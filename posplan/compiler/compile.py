"""The compiler's entry points: ``.rules`` files in, a :class:`Program` out (DESIGN.md §5).

Stages: load (parse each file, follow imports, add the prelude), declare (pass 1: the symbol
table), compile (pass 2: clauses, primitives, deductions, profiles, tasks), index.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from posplan.compiler.cache import cached_parse, load_program, store_program
from posplan.compiler.clauses import compile_clause
from posplan.compiler.decl_bodies import (
    compile_deduction,
    compile_primitive,
    compile_profile,
    compile_task,
)
from posplan.compiler.declarations import declare
from posplan.compiler.imports import LoadedFile, Loader
from posplan.compiler.literals import BodyCompiler, head_key
from posplan.compiler.program import Origin, Param, Program, Signature
from posplan.compiler.reporter import Reporter
from posplan.compiler.symbols import SymbolTable
from posplan.dsl import ast
from posplan.dsl.parser import gc_paused, parse_source
from posplan.dsl.source import Source
from posplan.errors import Diagnostic, SourceError
from posplan.plugins import plugins


@dataclass(frozen=True)
class Compilation:
    """The outcome of compiling: the program (None if there were errors) and every
    diagnostic, errors and warnings, in file order.
    """

    program: Program | None
    diagnostics: tuple[Diagnostic, ...]

    @property
    def errors(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == "error")

    @property
    def warnings(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == "warning")


_PLUGIN_MODES = {"-": "out", "+": "in"}


def _plugin_signatures(table: SymbolTable) -> None:
    """Plug-ins registered in Python are known without a declaration in any file. A
    parameter named ``-Position`` (``+Position``) is an output (input), as in a declaration.
    """
    for key, spec in plugins.items():
        if key not in table.signatures:
            params = tuple(
                Param(n.lstrip("-+"), t, _PLUGIN_MODES.get(n[:1], "any")) for n, t in spec.params
            )
            table.signatures[key] = Signature(
                spec.kind, spec.name, params, (), Origin("<plugin>", 0, 0)
            )


class _Linker:
    """Pass 2 over every item, collecting the pieces of the Program."""

    def __init__(self, table: SymbolTable, rep: Reporter) -> None:
        self.table = table
        self.rep = rep
        self.body = BodyCompiler(table, rep)
        self.clauses: list = []
        self.deductions: list = []
        self.primitives: dict = {}
        self.tasks: dict = {}
        self.profiles: dict = {}
        self.pending_profiles: list = []

    def item(self, item: ast.Item, source: Source) -> None:
        body, table = self.body, self.table
        if isinstance(item, ast.Clause):
            compiled = compile_clause(item, len(self.clauses), table, body)
            if compiled is not None:
                self.clauses.append(compiled)
        elif isinstance(item, ast.Declaration):
            kw = item.keyword
            if kw == "primitive":
                prim = compile_primitive(item, body)
                if prim is not None:
                    self.primitives[prim.indicator] = prim
            elif kw == "deduction" and item.head is not None:
                ded = compile_deduction(item, len(self.deductions), table, body)
                if ded is not None:
                    self.deductions.append(ded)
            elif kw == "profile" and isinstance(item.subject, ast.Atom):
                self.pending_profiles.append((source, item))
            elif kw == "task" and item.body:
                self._task(item)
        # Conjunctions under a negation anywhere in the item (a rule, a task, an effect's
        # conditions) become clauses of their own.
        self.clauses.extend(_aux(body, table, len(self.clauses), item))

    def _task(self, item: ast.Declaration) -> None:
        task = compile_task(item, self.body)
        if task is None:
            return
        key = f"{task.name}/{_arity(task.pattern)}"
        earlier = self.tasks.get(key)
        if earlier is not None:
            self.rep.error(
                "duplicate-task",
                f"task `{key}` is already defined at {earlier.origin}",
                item.subject.span,
                hint="give each task its own name",
            )
            return
        self.tasks[key] = task

    def finish_profiles(self) -> None:
        # Profiles name rules and tags, so they are read once every rule is known.
        for source, item in self.pending_profiles:
            self.rep.source = source
            prof = compile_profile(item, self.table, self.body)
            self.profiles[prof.name] = prof


def _too_deep(item: ast.Item, rep: Reporter, failed: set[int]) -> None:
    """Python's recursion limit, hit by a term nested hundreds of levels deep, as a
    diagnostic at the item instead of a traceback; ``failed`` remembers the item (by id) so
    that it is reported once.
    """
    failed.add(id(item))
    rep.error(
        "too-deep",
        "this item nests terms too deeply for posplan to compile",
        item.span,
        hint="build a long term with a rule, or split it",
    )


def link(files: Sequence[LoadedFile], rep: Reporter) -> Program | None:
    """Declare, then compile, every item of ``files`` (already in load order)."""
    table = SymbolTable()
    _plugin_signatures(table)
    too_deep: set[int] = set()
    # try/except, not a context manager per item: a file of 200,000 facts has as many items.
    for f in files:
        rep.source = f.source
        for item in f.tree.items:
            try:
                declare(item, table, rep)
            except RecursionError:
                _too_deep(item, rep, too_deep)
    linker = _Linker(table, rep)
    for f in files:
        rep.source = f.source
        for item in f.tree.items:
            if id(item) not in too_deep:
                try:
                    linker.item(item, f.source)
                except RecursionError:
                    _too_deep(item, rep, too_deep)
    linker.finish_profiles()
    if rep.failed:
        return None
    return Program(
        clauses=tuple(linker.clauses),
        deductions=tuple(linker.deductions),
        primitives=MappingProxyType(linker.primitives),
        signatures=MappingProxyType(dict(table.signatures)),
        parts=MappingProxyType(dict(table.parts)),
        profiles=MappingProxyType(linker.profiles),
        tasks=MappingProxyType(linker.tasks),
        dynamic=frozenset(table.dynamic),
        sources=tuple((f.source.path, _digest(f.source.text)) for f in files),
    )


def _aux(body: BodyCompiler, table: SymbolTable, first_id: int, item: ast.Item) -> list:
    """Clauses made for conjunctions under a negation or a query while compiling ``item``."""
    out = []
    while body.aux_clauses:
        head, lits = body.aux_clauses.pop(0)
        aux = ast.Clause(head, lits, "prolog", arrow=":-", span=item.span)
        table.heads.setdefault(head_key(head), body.rep.origin(item.span))
        compiled = compile_clause(aux, first_id + len(out), table, body, style="auxiliary")
        if compiled is not None:
            out.append(compiled)
    return out


def _arity(term) -> int:
    return len(term.args) if hasattr(term, "args") else 0


def _digest(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode()).hexdigest()[:16]


def check_rules(
    paths: Iterable[str | Path] = (),
    *,
    texts: Iterable[tuple[str, str]] = (),
    search_path: Iterable[str | Path] = (),
    use_cache: bool = True,
) -> Compilation:
    """Compile ``.rules`` files (and in-memory ``(name, text)`` pairs) and report
    everything; never raises for a problem in the rules themselves.
    """
    with gc_paused():
        return _check_rules(paths, texts, search_path, use_cache)


def _check_rules(paths, texts, search_path, use_cache) -> Compilation:
    paths, texts = list(paths), list(texts)  # read twice: iterators would be spent
    loader = Loader(cached_parse if use_cache else parse_source, search_path)
    # Every root file's folder is allowed from the start, so the first may import from the
    # last's folder as well as the last from the first's.
    loader.allow([Path(p).parent for p in paths] + [Path(name).parent for name, _ in texts])
    try:
        for path in paths:
            loader.load(Path(path))
        for name, text in texts:
            loader.load(Path(name), Source(name, text))
    except SourceError as exc:
        return Compilation(None, tuple(loader.diagnostics) + exc.diagnostics)
    rep = Reporter()
    rep.diagnostics.extend(loader.diagnostics)
    if rep.failed:
        return Compilation(None, tuple(rep.diagnostics))
    sources = [f.source for f in loader.files]
    if use_cache:
        # An unchanged set of files (same texts, same load order) links to the same program.
        hit = load_program(sources)
        if hit is not None:
            return Compilation(hit[0], tuple(rep.diagnostics) + hit[1])
    first = len(rep.diagnostics)
    program = link(loader.files, rep)
    if use_cache and program is not None:
        store_program(sources, program, rep.diagnostics[first:])
    return Compilation(program, tuple(rep.diagnostics))


def compile_rules(
    paths: Iterable[str | Path] = (),
    *,
    texts: Iterable[tuple[str, str]] = (),
    search_path: Iterable[str | Path] = (),
    use_cache: bool = True,
) -> Program:
    """Compile ``.rules`` files into a :class:`Program`; raises :class:`SourceError` with
    every error (and the warnings) when there are errors.
    """
    result = check_rules(paths, texts=texts, search_path=search_path, use_cache=use_cache)
    if result.program is None:
        raise SourceError(result.diagnostics)
    return result.program


def compile_text(text: str, path: str = "<text>", **options) -> Program:
    """Compile one rule text held in memory (with the prelude, unless it opts out)."""
    return compile_rules(texts=[(path, text)], **options)
