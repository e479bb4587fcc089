"""The compiled program: what the compiler hands to the planner (DESIGN.md §5).

A :class:`Program` is plain, immutable data: clauses whose variables are numbered slots,
each body literal classified (paper §2.3: query, goal, condition, action, ordering,
constraint, plus Prolog built-ins), an index from goal keys to clauses in comfort order with a
first-argument sub-index, and the declarations (primitives with effects, plug-in signatures,
deduction rules, profiles, task goals). ``posplan compile`` writes it as JSON
(:func:`posplan.compiler.json_io.program_to_json`) and
:func:`posplan.compiler.json_io.program_from_json` reads it back, so another planner can
embed the compiler's output without the parser.

The modules that work on a whole program take it as an argument and import this one, never
the other way round: its JSON in :mod:`~posplan.compiler.json_io`, its pure Horn part as
Prolog text in :mod:`~posplan.compiler.prolog` (``program_to_prolog``), agent profiles in
:mod:`~posplan.compiler.profiles` (``apply_profiles``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

from posplan.compiler.terms import Struct, Term, first_arg_key

#: The classification of a body literal (paper §2.3 and Table 6).
LITERAL_KINDS = ("query", "goal", "condition", "action", "ordering", "constraint", "builtin")


@dataclass(frozen=True, slots=True)
class Origin:
    """Where something was written: file, 1-based line and column."""

    path: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"


@dataclass(frozen=True, slots=True)
class Literal:
    """One classified body literal. ``term`` is the literal as a term: for a comparison or
    an ordering it is ``op(Left, Right)``; for a query it is the queried term.
    """

    kind: str
    term: Term
    negated: bool
    origin: Origin


@dataclass(frozen=True, slots=True)
class Clause:
    """A compiled clause. ``key`` is the goal key its head answers (see :func:`goal_key`);
    ``var_names[i]`` is the source name of slot ``i``; ``comfort`` is its comfort cost
    (paper §2.2 rule 6; lower is tried first), ``tags`` the names profiles may adjust it by.
    """

    id: int
    key: str
    head: Term
    body: tuple[Literal, ...]
    var_names: tuple[str, ...]
    style: str
    name: str | None
    comfort: float
    tags: tuple[str, ...]
    meta: tuple[tuple[str, Term], ...]
    origin: Origin
    pure: bool

    @property
    def nvars(self) -> int:
        return len(self.var_names)


@dataclass(frozen=True, slots=True)
class Param:
    """A declared parameter: its name, its type (``part``, ``position``...) or None, and
    its mode: ``in``, ``out`` or ``any``.
    """

    name: str
    type: str | None
    mode: str = "any"


@dataclass(frozen=True, slots=True)
class Signature:
    """A plug-in relation, constraint or function declared in a rule file (or by Python)."""

    kind: str
    name: str
    params: tuple[Param, ...]
    meta: tuple[tuple[str, Term], ...]
    origin: Origin

    @property
    def indicator(self) -> str:
        return f"{self.name}/{len(self.params)}"


@dataclass(frozen=True, slots=True)
class Effect:
    """``initiates`` or ``terminates`` a fluent, when the conditions hold (Table 6,
    Check-Consistency-of-Plan). Variables are slots of the primitive's clause.
    """

    kind: str
    fluent: Term
    conditions: tuple[Literal, ...]


@dataclass(frozen=True, slots=True)
class Primitive:
    """A primitive motion (paper §2.1, Tables 1–2): its action term pattern, properties
    (``duration`` in seconds, ``part``, ``pivot``...), and effects.
    """

    name: str
    pattern: Term
    var_names: tuple[str, ...]
    properties: tuple[tuple[str, Term], ...]
    effects: tuple[Effect, ...]
    origin: Origin

    @property
    def indicator(self) -> str:
        return f"{self.name}/{len(self.pattern.args) if isinstance(self.pattern, Struct) else 0}"


@dataclass(frozen=True, slots=True)
class Adjustment:
    """One change a profile makes: ``op`` is ``+``, ``-`` or ``=`` on the comfort cost of the
    rules named ``target`` or tagged with it.
    """

    target: str
    op: str
    amount: float


@dataclass(frozen=True, slots=True)
class Profile:
    """An agent profile such as ``weak-waist`` (paper §4): comfort-cost adjustments."""

    name: str
    adjustments: tuple[Adjustment, ...]
    meta: tuple[tuple[str, Term], ...]
    origin: Origin


@dataclass(frozen=True, slots=True)
class Task:
    """A task goal that a task file may pose (``pick-up(Agent, Object)``) and the literals it
    expands into; variables are slots of ``pattern`` and ``body`` together.
    """

    name: str
    pattern: Term
    body: tuple[Literal, ...]
    var_names: tuple[str, ...]
    meta: tuple[tuple[str, Term], ...]
    origin: Origin


@dataclass(frozen=True, slots=True)
class PredicateIndex:
    """Clauses answering one goal key, in comfort order, and the same split by the first
    argument: ``by_first[k]`` holds, in order, the clauses whose first head argument has key
    ``k`` or is a variable; ``var_first`` the clauses whose first argument is a variable.
    """

    clauses: tuple[int, ...]
    by_first: Mapping[str, tuple[int, ...]]
    var_first: tuple[int, ...]

    def candidates(self, first: str | None) -> tuple[int, ...]:
        """The clauses that can match a call whose first argument has key ``first``."""
        if first is None:
            return self.clauses
        return self.by_first.get(first, self.var_first)


def goal_key(term: Term) -> str:
    """The key under which a head is indexed and a call looked up.

    ``name/arity`` for a plain predicate; for the paper's ``achieve(Agent, Goal, Interval)``
    it is ``achieve:goal/arity``, since every planning rule has the head functor
    ``achieve/3`` and only the goal inside tells them apart.
    """
    if isinstance(term, Struct):
        if term.name == "achieve" and len(term.args) == 3:
            inner = term.args[1]
            if isinstance(inner, Struct):
                return f"achieve:{inner.name}/{len(inner.args)}"
            if isinstance(inner, str):
                return f"achieve:{inner}/0"
        return f"{term.name}/{len(term.args)}"
    return f"{term}/0"


def index_first_arg(head: Term) -> str | None:
    """The first-argument key of a head: for ``achieve`` heads, that of the goal's first
    argument (``positioned-at(Ag.Hand, ...)`` is keyed by its part path).
    """
    if isinstance(head, Struct) and head.name == "achieve" and len(head.args) == 3:
        return first_arg_key(head.args[1])
    return first_arg_key(head)


def build_index(clauses: tuple[Clause, ...]) -> dict[str, PredicateIndex]:
    """Group clauses by key, order each group by comfort (stable: source order breaks ties,
    so Prolog programs keep Prolog's order) and sub-index it by first argument.
    """
    groups: dict[str, list[Clause]] = {}
    for clause in clauses:
        groups.setdefault(clause.key, []).append(clause)
    index: dict[str, PredicateIndex] = {}
    for key, group in groups.items():
        group.sort(key=lambda c: c.comfort)
        order = tuple(c.id for c in group)
        firsts = [index_first_arg(c.head) for c in group]
        var_first = tuple(c.id for c, k in zip(group, firsts) if k is None)
        index[key] = PredicateIndex(order, MappingProxyType(_by_first(order, firsts)), var_first)
    return index


def _by_first(order: tuple[int, ...], firsts: list[str | None]) -> dict[str, tuple[int, ...]]:
    """For each first-argument key (in order of first appearance), the clauses with that key
    or a variable there, in order. One pass, then a merge per key with the variable-first
    clauses: a predicate of n facts with distinct first arguments costs O(n), not O(n²).
    """
    positions: dict[str, list[int]] = {}
    var_positions: list[int] = []
    for pos, k in enumerate(firsts):
        if k is None:
            var_positions.append(pos)
        else:
            positions.setdefault(k, []).append(pos)
    by_first: dict[str, tuple[int, ...]] = {}
    for k, own in positions.items():
        if var_positions:
            merged = sorted(own + var_positions)
        else:
            merged = own
        by_first[k] = tuple([order[p] for p in merged])
    return by_first


@dataclass(frozen=True)
class Program:
    """A compiled rule program. Build it with :func:`posplan.compiler.compile_rules`."""

    clauses: tuple[Clause, ...]
    deductions: tuple[Clause, ...]
    primitives: Mapping[str, Primitive]
    signatures: Mapping[str, Signature]
    parts: Mapping[str, tuple[tuple[str, Term], ...]]
    profiles: Mapping[str, Profile]
    tasks: Mapping[str, Task]
    dynamic: frozenset[str]
    sources: tuple[tuple[str, str], ...]
    profile_names: tuple[str, ...] = ()
    index: Mapping[str, PredicateIndex] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.index:
            object.__setattr__(self, "index", MappingProxyType(build_index(self.clauses)))

    def candidates(self, call: Term) -> tuple[Clause, ...]:
        """Clauses whose heads may unify with ``call``, in comfort order."""
        entry = self.index.get(goal_key(call))
        if entry is None:
            return ()
        return tuple(self.clauses[i] for i in entry.candidates(index_first_arg(call)))

    def defines(self, key: str) -> bool:
        return key in self.index

    def clause_named(self, name: str) -> Clause | None:
        for clause in self.clauses:
            if clause.name == name:
                return clause
        return None

    def evolve(self, **changes: object) -> Program:
        changes.setdefault("index", {})
        return replace(self, **changes)
