"""A query's answers as text: each goal variable's value written as Prolog writes it
(paper §2.3: rules are Horn clauses "as in Prolog"; ``posplan query`` prints these).
"""

from __future__ import annotations

from collections.abc import Sequence

from posplan.compiler.program import Clause
from posplan.compiler.terms import Var
from posplan.compiler.writer import term_text
from posplan.engine.runtime import RTerm, resolve


def answer_names(clause: Clause) -> list[tuple[int, str]]:
    """The query clause's variables that an answer reports: ``(slot, name)`` in order of
    first appearance, without the anonymous ``_``.
    """
    return [(i, n) for i, n in enumerate(clause.var_names) if n != "_"]


def answer_texts(clause: Clause, values: Sequence[RTerm]) -> dict[str, str]:
    """One solution as ``{variable name: value as Prolog text}``."""
    names: dict[int, Var] = {}
    return {name: term_text(resolve(values[slot], names)) for slot, name in answer_names(clause)}
