"""The symbol table: every name a program knows, with where it was declared (DESIGN.md §5).

Built in one pass over all items before any body is compiled, so that a rule may use a
predicate defined further down or in another file. Names are ``name/arity`` indicators; the
paper's planning goals are keyed ``achieve:goal/arity`` (see
:func:`posplan.compiler.program.goal_key`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from posplan.compiler.program import Origin, Param, Signature
from posplan.compiler.terms import Term

#: Prolog built-ins of the pure Horn subset, and the paper's literal forms.
BUILTINS = frozenset(
    [
        *("=/2", "\\=/2", "==/2", "\\==/2", "is/2"),  # unification, identity, evaluation
        *("</2", "=</2", ">/2", ">=/2", "=:=/2", "=\\=/2"),  # arithmetic comparison
        *("@</2", "@>/2", "@=</2", "@>=/2"),  # the standard order of terms
        *("true/0", "fail/0", "false/0", "not/1", "\\+/1"),  # control, negation as failure
    ]
)

#: Literal forms of the paper (§2.3) that the compiler classifies by their functor.
PAPER_FORMS = {"achieve/3": "goal", "holdat/2": "condition", "happen/2": "action"}


@dataclass(slots=True)
class PrimitiveInfo:
    """What pass 1 learns of a primitive: its parameters and the fluents it changes."""

    name: str
    params: tuple[Param, ...]
    origin: Origin
    fluents: set[str] = field(default_factory=set)


@dataclass(slots=True)
class SymbolTable:
    """Names known to one compilation, each with its origin."""

    signatures: dict[str, Signature] = field(default_factory=dict)
    primitives: dict[str, PrimitiveInfo] = field(default_factory=dict)
    parts: dict[str, tuple[tuple[str, Term], ...]] = field(default_factory=dict)
    part_origins: dict[str, Origin] = field(default_factory=dict)
    heads: dict[str, Origin] = field(default_factory=dict)
    deduction_heads: dict[str, Origin] = field(default_factory=dict)
    dynamic: set[str] = field(default_factory=set)
    rule_names: dict[str, Origin] = field(default_factory=dict)
    tags: set[str] = field(default_factory=set)
    profiles: dict[str, Origin] = field(default_factory=dict)
    tasks: dict[str, Origin] = field(default_factory=dict)

    # --- look-ups used by the checks -----------------------------------------------------

    def signature(self, indicator: str) -> Signature | None:
        return self.signatures.get(indicator)

    def fluents(self) -> set[str]:
        """Indicators that can hold in the world: relations, effects, deduced and
        clause-defined conditions, dynamic predicates.
        """
        out = {k for k, s in self.signatures.items() if s.kind == "relation"}
        for info in self.primitives.values():
            out |= info.fluents
        out |= set(self.deduction_heads)
        out |= {k for k in self.heads if not k.startswith("achieve:")}
        out |= self.dynamic
        return out

    def achievable(self) -> set[str]:
        """Goal indicators an ``achieve`` literal may name: rule-reduced goals, declared
        constraints and relations, and fluents of primitive effects.
        """
        out = {k.split(":", 1)[1] for k in self.heads if k.startswith("achieve:")}
        out |= {k for k, s in self.signatures.items() if s.kind in ("constraint", "relation")}
        for info in self.primitives.values():
            out |= info.fluents
        out |= set(self.deduction_heads)
        return out

    def callable(self) -> set[str]:
        """Indicators a plain call may name."""
        out = {k for k in self.heads if not k.startswith("achieve:")}
        out |= self.dynamic | set(BUILTINS) | set(PAPER_FORMS)
        out |= {k for k, s in self.signatures.items() if s.kind != "function"}
        out |= set(self.deduction_heads)
        return out

    def defined_by_clauses(self, indicator: str) -> bool:
        return indicator in self.heads or indicator in self.dynamic


def arities_of(name: str, indicators: set[str]) -> list[str]:
    """The indicators in ``indicators`` with this name, whatever their arity."""
    return sorted(i for i in indicators if i.rsplit("/", 1)[0] == name)
