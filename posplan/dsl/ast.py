"""The abstract syntax of the motion-rule language (paper §2.3, Tables 3–4).

Every node is a frozen dataclass that keeps the :class:`Span` of the text it came from, so
that the compiler can point at the place of a mistake. The parser builds these nodes through
a Lark transformer; nothing after the parser ever sees a Lark tree.

Terms follow Prolog: variables, atoms (with inner hyphens: ``within-view-of``), numbers,
strings, compound terms, lists, plus the paper's part paths (``Ag.Hand``: the part ``Hand`` of
the agent ``Ag``). Body literals are the paper's queries (``?G``, ``?not G``), Prolog's
negation (``\\+ G``), comparisons (temporal orderings or arithmetic, told apart by the
compiler), plain calls (``achieve(...)``, ``holdat(...)``, ``happen(...)``, Prolog goals) and,
inside declarations, properties (``duration 1.0``, ``initiates positioned-at(P, G)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True)
class Span:
    """A region of source text: 1-based line and column of its first and last characters."""

    line: int
    column: int
    end_line: int
    end_column: int

    def __str__(self) -> str:
        return f"{self.line}:{self.column}"


NO_SPAN = Span(0, 0, 0, 0)


def _span_field() -> Span:
    # Spans never take part in equality: parse(fmt(x)) must equal parse(x) up to spans.
    return field(default=NO_SPAN, compare=False, repr=False)


# --- terms -------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Var:
    """A logic variable; ``_`` alone is anonymous (each occurrence a fresh variable)."""

    name: str
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Atom:
    """A constant symbol such as ``pelvis``, ``within-view-of`` or ``'hello world'``."""

    name: str
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Number:
    """An integer or a floating-point number (units are those of the relation using it)."""

    value: int | float
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class String:
    """A double-quoted string: file names in imports, documentation in metadata."""

    value: str
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Compound:
    """A compound term ``functor(arg, ...)``; also operators: ``T2 - T1`` is ``-(T2, T1)``."""

    functor: str
    args: tuple[Term, ...]
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class ListTerm:
    """A list ``[a, b | Tail]``; ``tail`` is None for a proper list. Intervals are lists."""

    items: tuple[Term, ...]
    tail: Term | None = None
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class PartPath:
    """A body part of an agent: ``Ag.Hand`` (paper Table 3), owner and part each a variable
    or an atom.
    """

    owner: Var | Atom
    part: Var | Atom
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Typed:
    """``Name: type`` inside the parameter list of a declaration (``Position: position``)."""

    term: Term
    type: Term
    span: Span = _span_field()


Term = Var | Atom | Number | String | Compound | ListTerm | PartPath | Typed


# --- body literals -----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Call:
    """A goal, a condition or an action written as a plain term: ``achieve(...)``,
    ``holdat(...)``, ``happen(...)`` or any Prolog goal. The compiler classifies it.
    """

    term: Term
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Query:
    """``?G`` (asked of the world, Table 6 step 2.1), ``?not G`` and ``\\+ G`` (negation as
    failure). ``prolog`` is True for the ``\\+`` spelling, kept so the formatter keeps it.
    """

    term: Term
    negated: bool = False
    prolog: bool = False
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Comparison:
    """``left op right`` with op one of ``= \\= == \\== is < =< > >= =:= =\\= @< @> @=< @>=``.

    Between time points it is a temporal ordering (Table 6 step 2.2), otherwise a Prolog
    built-in; the compiler decides from where the variables occur.
    """

    op: str
    left: Term
    right: Term
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Property:
    """``key value [if cond and cond ...]`` inside a declaration body: ``duration 1.0``,
    ``initiates holding(Ag, Obj) if free(Hand)``.
    """

    key: str
    value: Term
    conditions: tuple[Literal, ...] = ()
    span: Span = _span_field()


Literal = Call | Query | Comparison | Property


# --- items -------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class MetaItem:
    """``key = value`` in a metadata list: ``[comfort = 2, tags = [bending]]``."""

    key: str
    value: Term
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Clause:
    """A Horn clause. ``style`` is how it was written: ``fact`` (``h.``), ``prolog``
    (``h :- b.``), ``paper`` (``b => h.``) or ``rule`` (``rule name [meta]: b => h.``).
    """

    head: Term
    body: tuple[Literal, ...]
    style: str
    name: str | None = None
    meta: tuple[MetaItem, ...] = ()
    arrow: str = "=>"
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Declaration:
    """``keyword subject [meta] [: body [=> head]].`` for the declaration keywords
    ``import``, ``no``, ``part``, ``relation``, ``constraint``, ``function``, ``primitive``,
    ``deduction``, ``profile`` and ``task`` (see docs/language.md).
    """

    keyword: str
    subject: Term
    meta: tuple[MetaItem, ...] = ()
    body: tuple[Literal, ...] = ()
    head: Term | None = None
    span: Span = _span_field()


@dataclass(frozen=True, slots=True)
class Directive:
    """A Prolog directive ``:- dynamic p/1.``; only ``dynamic`` and ``discontiguous``
    are meaningful to posplan.
    """

    body: tuple[Literal, ...]
    span: Span = _span_field()


Item = Clause | Declaration | Directive


@dataclass(frozen=True, slots=True)
class RuleFile:
    """One parsed ``.rules`` file: its items in source order."""

    path: str
    items: tuple[Item, ...]
    span: Span = _span_field()
