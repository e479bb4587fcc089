"""The parser on declarations: imports, parts, signatures, primitives, profiles, tasks.

AST equality ignores spans, so each group also checks a few spans (line and column) directly.
"""

from __future__ import annotations

import pytest
from helpers.ast_build import C, L, T, at, items, one

from posplan.dsl import ast
from posplan.dsl.ast import Atom as A
from posplan.dsl.ast import (
    Call,
    Comparison,
    Declaration,
    Directive,
    MetaItem,
    Property,
    Query,
)
from posplan.dsl.ast import Number as N
from posplan.dsl.ast import Var as V

# --- declarations ------------------------------------------------------------------------


def test_imports_and_no_prelude():
    assert items('import reach.\nimport "lib/my.rules".\nno prelude.') == (
        Declaration("import", A("reach")),
        Declaration("import", ast.String("lib/my.rules")),
        Declaration("no", A("prelude")),
    )
    second = items('import reach.\nimport "lib/my.rules".')[1]
    assert at(second) == (2, 1)
    assert at(second.subject) == (2, 8)


def test_part():
    decl = one('part left_hand [pivot = left_shoulder, doc = "palm"].')
    assert decl == Declaration(
        "part",
        A("left_hand"),
        (MetaItem("pivot", A("left_shoulder")), MetaItem("doc", ast.String("palm"))),
    )


@pytest.mark.parametrize("keyword", ["relation", "constraint", "function"])
def test_signatures_with_types_and_modes(keyword):
    decl = one(f'{keyword} near(Position: position, -Out: part, +In: term, Any) [doc = "d"].')
    assert decl == Declaration(
        keyword,
        C(
            "near",
            T(V("Position"), "position"),
            T(C("-", V("Out")), "part"),
            T(C("+", V("In")), "term"),
            V("Any"),
        ),
        (MetaItem("doc", ast.String("d")),),
    )
    assert at(decl.subject.args[1]) == (1, len(keyword) + 27)


def test_signature_without_parameters():
    assert one("relation raining.") == Declaration("relation", A("raining"))


def test_primitive_with_meta_and_conditional_effects():
    text = (
        "primitive lift(Ag: agent, Hand: part, Obj: object) [duration = 0.8, part = Hand]:\n"
        "    initiates lifted(Obj) if ?holding(Ag, Hand, Obj) and free(Hand),\n"
        "    terminates on(Obj, table)."
    )
    decl = one(text)
    assert decl == Declaration(
        "primitive",
        C("lift", T(V("Ag"), "agent"), T(V("Hand"), "part"), T(V("Obj"), "object")),
        (MetaItem("duration", N(0.8)), MetaItem("part", V("Hand"))),
        (
            Property(
                "initiates",
                C("lifted", V("Obj")),
                (Query(C("holding", V("Ag"), V("Hand"), V("Obj"))), Call(C("free", V("Hand")))),
            ),
            Property("terminates", C("on", V("Obj"), A("table"))),
        ),
    )
    assert at(decl.body[0]) == (2, 5)
    assert at(decl.body[0].conditions[1]) == (2, 58)
    assert at(decl.body[1]) == (3, 5)


def test_deduction():
    decl = one("deduction carried: holding(_Ag, H, O), at(H, P) => at(O, P).")
    assert decl == Declaration(
        "deduction",
        A("carried"),
        body=(Call(C("holding", V("_Ag"), V("H"), V("O"))), Call(C("at", V("H"), V("P")))),
        head=C("at", V("O"), V("P")),
    )


def test_profile():
    decl = one("profile weak-waist: bending + 5, reach_far - 1, other = 1.")
    assert decl == Declaration(
        "profile",
        A("weak-waist"),
        body=(
            Call(C("+", A("bending"), N(5))),
            Call(C("-", A("reach_far"), N(1))),
            Comparison("=", A("other"), N(1)),
        ),
    )


def test_task():
    decl = one('task pick-up(Ag, Obj) [doc = "x"]: achieve(Ag, holding(Ag, H, Obj), [T0, T1]).')
    assert decl == Declaration(
        "task",
        C("pick-up", V("Ag"), V("Obj")),
        (MetaItem("doc", ast.String("x")),),
        (
            Call(
                C("achieve", V("Ag"), C("holding", V("Ag"), V("H"), V("Obj")), L(V("T0"), V("T1")))
            ),
        ),
    )


def test_directives():
    first, second, third = items(
        ":- dynamic p/1, q/2.\n:- discontiguous r/0.\n:- initialization(main)."
    )
    assert first == Directive((Call(C("dynamic", C("/", A("p"), N(1)), C("/", A("q"), N(2)))),))
    assert second == Directive((Call(C("discontiguous", C("/", A("r"), N(0)))),))
    # Other directives parse; the compiler refuses them.
    assert third == Directive((Call(C("initialization", A("main"))),))
    assert at(first) == (1, 1)
    assert at(first.body[0].term.args[1]) == (1, 17)
    assert at(third) == (3, 1)
