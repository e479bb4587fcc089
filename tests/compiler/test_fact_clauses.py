"""Compiling plain facts by the compiler's short path (posplan.compiler.clauses): the same
clauses and the same diagnostics as the general path of every check gives.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from posplan.compiler import clauses
from posplan.compiler.compile import check_rules

DECLS = """\
relation within-reach(Position: position, Part: part).
part right_hand.
"""
TERMS = st.sampled_from(
    [
        "a",
        "X",
        "_",
        "_Y",
        "1",
        "-2.5",
        '"s"',
        "[a, X]",
        "[X | T]",
        "f(X, X)",
        "g(h(Z))",
        "within-reach(P, Ag.right_hand)",
        "Ag.right_hand",
        "achieve(Ag, g, [T1, T2])",
        "holdat(f, T)",
        "[]",
    ]
)
FACTS = st.lists(
    st.builds(
        lambda n, a: f"{n}({', '.join(a)}).",
        st.sampled_from(["p", "q", "'r s'"]),
        st.lists(TERMS, min_size=1, max_size=3),
    ),
    min_size=1,
    max_size=8,
)


def compiled(text: str) -> tuple[object, object]:
    result = check_rules(texts=[("t.rules", text)], use_cache=False)
    program = result.program.clauses if result.program is not None else None
    return program, [d.render() for d in result.diagnostics]


@settings(max_examples=80, deadline=None, derandomize=True)
@given(facts=FACTS)
def test_plain_facts_compile_as_the_general_path_compiles_them(facts):
    text = "no prelude.\n" + DECLS + "\n".join(facts) + "\n"
    short = compiled(text)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(clauses, "_plain_fact", lambda nodes, table: False)
        general = compiled(text)
    assert short == general
