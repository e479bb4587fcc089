"""The compiled Program (DESIGN.md §5): literal kinds (paper §2.3), variable slots, goal keys
and declarations. The index and profiles are in test_program_index.py."""

from __future__ import annotations

import pytest
from helpers.compiled import PAPER, compile_, kinds, part

from posplan.compiler.compile import compile_rules
from posplan.compiler.program import LITERAL_KINDS, goal_key
from posplan.compiler.terms import NIL, Str, Struct, Var, make_list
from posplan.errors import SourceError


@pytest.fixture(scope="module")
def paper():
    return compile_rules([PAPER], use_cache=False)


# --- the paper's rules ------------------------------------------------------------------


def test_paper_rule1_body_kinds(paper):
    rule = paper.clause_named("reach_far")
    assert kinds(rule) == [
        "condition",
        "query",
        "goal",
        "constraint",
        "constraint",
        "constraint",
        "action",
    ]
    # `?not holdat(...)` is a negated query; nothing else in Rule 1 is negated.
    assert [lit.negated for lit in rule.body] == [False, True] + [False] * 5
    assert rule.style == "rule" and rule.name == "reach_far" and not rule.pure
    assert set(kinds(rule)) <= set(LITERAL_KINDS)


def test_paper_rule2_kinds_and_swapped_head(paper):
    rule = paper.clause_named("horizontal_reach")
    assert kinds(rule) == ["query", "goal"]
    assert rule.var_names == ("Ag", "GoalPos", "Hand", "T1", "T2", "PelPos")
    ag, goal_pos, hand, t1, t2 = (Var(i) for i in range(5))
    # Written `within-horizontal-reach(Ag.Hand, GoalPos)`; compiled in the declared order.
    assert rule.head == Struct(
        "achieve",
        (ag, Struct("within-horizontal-reach", (goal_pos, part(ag, hand))), make_list([t1, t2])),
    )


def test_paper_goal_keys_and_origins(paper):
    assert [c.key for c in paper.clauses] == [
        "achieve:positioned-at/2",
        "achieve:within-horizontal-reach/2",
    ]
    assert goal_key(paper.clauses[0].head) == "achieve:positioned-at/2"
    assert paper.clauses[0].origin.line == 5 and paper.clauses[0].origin.path.endswith(
        "paper.rules"
    )
    lit = paper.clauses[0].body[1]
    assert (lit.origin.line, lit.origin.column) == (7, 5)
    rule = paper.clauses[0]
    assert rule.var_names == ("Ag", "Hand", "GoalPos", "T1", "T3", "T2", "Pivot")
    assert rule.nvars == 7
    # holdat(within-view-of(GoalPos, Ag.eyes), T1)
    assert rule.body[0].term == Struct(
        "holdat", (Struct("within-view-of", (Var(2), part(Var(0), "eyes"))), Var(3))
    )


def test_paper_rule1_goal_finds_rule2(paper):
    subgoal = paper.clause_named("reach_far").body[2].term
    assert [c.name for c in paper.candidates(subgoal)] == ["horizontal_reach"]


# --- classification on small texts -------------------------------------------------------

KINDS_TEXT = r"""
rule walk_there:
    happen(walk(Ag, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2]).
rule kinds:
    holdat(within-view-of(P, Ag.eyes), T1),
    ?within-comfortable-reach(P, Ag.right_hand),
    achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2]),
    achieve(Ag, balanced(Ag), [T2, T3]),
    happen(move(Ag, Ag.right_shoulder, Ag.right_hand, P), [T2, T3]),
    T3 - T2 >= 0.5,
    T1 =< T2,
    N is 1 + 2, N < 3,
    ?not holdat(holding(Ag, Ag.right_hand, _), T1),
    \+ within-view-of(P, Ag.head)
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T3]).
"""


def test_every_literal_kind():
    p = compile_(KINDS_TEXT)
    rule = p.clause_named("kinds")
    assert kinds(rule) == [
        "condition",
        "query",
        "goal",
        "constraint",
        "action",
        "ordering",
        "ordering",
        "builtin",
        "builtin",
        "query",
        "query",
    ]
    assert [lit.negated for lit in rule.body][-2:] == [True, True]
    assert rule.var_names == ("Ag", "P", "T1", "T3", "T2", "N", "_")
    t3, t2 = Var(3), Var(4)
    assert rule.body[5].term == Struct(">=", (Struct("-", (t3, t2)), 0.5))
    assert rule.body[7].term == Struct("is", (Var(5), Struct("+", (1, 2))))


def test_orderings_need_only_time_variables():
    p = compile_(
        "rule r:\n"
        "    happen(walk(Ag, P), [T1, T2]),\n"
        "    T2 - T1 >= 0.5, T1 = T2, T1 < 3, X = 2, X < 3, T1 < X, T1 == T2\n"
        "    => achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2]).\n"
    )
    rule = p.clauses[0]
    # A number beside time variables keeps an ordering; any other variable, or an operator
    # that is not an ordering (`==`), makes it a builtin.
    assert kinds(rule) == [
        "action",
        "ordering",
        "ordering",
        "ordering",
        "builtin",
        "builtin",
        "builtin",
        "builtin",
    ]


def test_prolog_program_kinds_keys_and_purity():
    p = compile_(
        "no prelude.\n"
        "app([], L, L).\n"
        "app([H|T], L, [H|R]) :- app(T, L, R).\n"
        "small(X) :- X < 3, \\+ app(_, _, X), not(app(X, [], [])).\n"
        "go :- small(1).\n"
    )
    assert [c.key for c in p.clauses] == ["app/3", "app/3", "small/1", "go/0"]
    assert [c.style for c in p.clauses] == ["fact", "prolog", "prolog", "prolog"]
    assert all(c.pure for c in p.clauses)
    assert goal_key(p.clauses[0].head) == "app/3"
    assert goal_key("go") == "go/0"
    small = p.clauses[2]
    assert kinds(small) == ["builtin", "goal", "goal"]
    assert [lit.negated for lit in small.body] == [False, True, True]
    # `_` is a fresh slot at each occurrence.
    assert small.var_names == ("X", "_", "_")
    assert small.body[1].term == Struct("app", (Var(1), Var(2), Var(0)))
    # Slots are numbered per clause; `var_names` names each one.
    cons = p.clauses[1]
    assert sorted(cons.var_names) == ["H", "L", "R", "T"]
    h, t, lst, r = (Var(cons.var_names.index(n)) for n in ("H", "T", "L", "R"))
    assert cons.head == Struct("app", (Struct("[|]", (h, t)), lst, Struct("[|]", (h, r))))
    assert cons.body[0].term == Struct("app", (t, lst, r))
    assert p.clauses[0].head == Struct("app", (NIL, Var(0), Var(0)))
    named = compile_("no prelude.\np(_X, _X, _, _).\n").clauses[0]
    assert named.var_names == ("_X", "_", "_")
    assert named.head == Struct("p", (Var(0), Var(0), Var(1), Var(2)))


def test_world_queries_make_a_clause_impure():
    p = compile_("seen(P) :- ?within-view-of(P, me.eyes).\nn(1).\n")
    assert [(c.key, kinds(c), c.pure) for c in p.clauses] == [
        ("seen/1", ["query"], False),
        ("n/1", [], True),
    ]


# --- declarations ------------------------------------------------------------------------

DECLS = r"""
primitive push(Ag: agent, Hand: part, Obj: object) [duration = 1.5, part = Hand]:
    initiates moved(Obj) if ?holding(Ag, Hand, Obj) and \+ fixed(Obj),
    terminates resting(Obj).
fixed(wall).
deduction stacked: on-top-of(A, B), on-top-of(B, C) => above(A, C).
task fetch(Ag, Obj) [doc = "bring it"]:
    ?goal-position-of(Obj, P),
    achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]),
    T2 - T1 >= 0.5.
"""


def test_primitives_and_effects():
    p = compile_(DECLS)
    assert {"move/4", "walk/2", "grasp/3", "lift/3", "push/3"} <= set(p.primitives)
    push = p.primitives["push/3"]
    assert push.indicator == "push/3" and push.var_names == ("Ag", "Hand", "Obj")
    assert push.pattern == Struct("push", (Var(0), Var(1), Var(2)))
    assert dict(push.properties)["duration"] == 1.5
    moved, resting = push.effects
    assert (moved.kind, moved.fluent) == ("initiates", Struct("moved", (Var(2),)))
    assert [(c.kind, c.negated, c.term) for c in moved.conditions] == [
        ("query", False, Struct("holding", (Var(0), Var(1), Var(2)))),
        ("goal", True, Struct("fixed", (Var(2),))),
    ]
    assert (resting.kind, resting.fluent, resting.conditions) == (
        "terminates",
        Struct("resting", (Var(2),)),
        (),
    )
    assert (push.origin.line, push.origin.column) == (2, 1)
    lift = p.primitives["lift/3"]
    assert lift.effects[0].conditions[0].term == Struct("holding", (Var(0), Var(1), Var(2)))


def test_primitive_property_variables_are_pattern_slots():
    p = compile_(DECLS)
    # `part = Hand` must name the pattern's `Hand` (slot 1), not a fresh slot 0 (`Ag`).
    assert dict(p.primitives["push/3"].properties)["part"] == Var(1)
    move = p.primitives["move/4"]
    assert dict(move.properties)["part"] == Var(move.var_names.index("Part"))


def test_deductions_signatures_parts():
    p = compile_(DECLS)
    assert [(d.name, d.key, d.style) for d in p.deductions] == [
        ("carried", "positioned-at/2", "deduction"),
        ("stacked", "above/2", "deduction"),
    ]
    stacked = p.deductions[1]
    assert stacked.head == Struct("above", (Var(0), Var(1)))
    assert [(lit.kind, lit.term) for lit in stacked.body] == [
        ("query", Struct("on-top-of", (Var(0), Var(2)))),
        ("query", Struct("on-top-of", (Var(2), Var(1)))),
    ]
    # Deductions are not planning clauses.
    assert [c.key for c in p.clauses] == ["fixed/1"]
    sig = p.signatures["position-of/3"]
    assert (sig.kind, sig.indicator) == ("relation", "position-of/3")
    assert [(q.name, q.type, q.mode) for q in sig.params] == [
        ("Position", "position", "out"),
        ("Part", "part", "any"),
        ("Condition", "term", "any"),
    ]
    assert p.signatures["maximum/1"].kind == "constraint"
    assert dict(p.parts["pelvis"])["pivot"] == "toes"


def test_tasks():
    p = compile_(DECLS)
    task = p.tasks["fetch/2"]
    assert task.pattern == Struct("fetch", (Var(0), Var(1)))
    assert task.var_names == ("Ag", "Obj", "P", "T1", "T2")
    assert [lit.kind for lit in task.body] == ["query", "constraint", "ordering"]
    assert task.meta == (("doc", Str("bring it")),)


def test_negated_conjunction_makes_an_auxiliary_clause():
    p = compile_("no prelude.\na(X) :- p(X), \\+ (q(X), p(X)).\np(1).\nq(2).\n")
    assert [(c.key, c.style) for c in p.clauses] == [
        ("a/1", "prolog"),
        ("$neg1/1", "auxiliary"),
        ("p/1", "fact"),
        ("q/1", "fact"),
    ]
    negated = p.clauses[0].body[1]
    assert (negated.kind, negated.negated, negated.term) == (
        "goal",
        True,
        Struct("$neg1", (Var(0),)),
    )
    aux = p.clauses[1]
    assert aux.head == Struct("$neg1", (Var(0),)) and aux.pure
    assert [lit.term for lit in aux.body] == [Struct("q", (Var(0),)), Struct("p", (Var(0),))]
    assert [c.id for c in p.clauses] == [0, 1, 2, 3]


def test_negated_conjunction_in_a_task():
    p = compile_("no prelude.\np(1).\nq(2).\ntask t(X): p(X), \\+ (q(X), p(X)).\n")
    called = p.tasks["t/1"].body[1].term
    assert p.candidates(called), f"no clause defines {called}"


def test_no_prelude_removes_its_declarations():
    p = compile_("no prelude.\np(1).\n")
    assert (dict(p.primitives), dict(p.signatures), dict(p.parts)) == ({}, {}, {})
    assert p.deductions == () and [s[0] for s in p.sources] == ["t.rules"]
    text = (
        "no prelude.\n"
        "rule r: happen(move(Ag, P, H, G), [T1, T2]) => achieve(Ag, at(G), [T1, T2]).\n"
    )
    with pytest.raises(SourceError) as info:
        compile_(text)
    [err] = info.value.errors
    assert (err.code, err.message) == ("unknown-primitive", "unknown primitive `move/4`")
    assert (err.line, err.column) == (2, 16)
    # With the prelude the same rule compiles (with singleton warnings only).
    assert compile_(text.replace("no prelude.\n", "")).clauses[0].body[0].kind == "action"


@pytest.mark.parametrize(
    "head",
    [
        "p",
        "p(a, B)",
        "achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2])",
        "achieve(Ag, done, [T1, T2])",
        "achieve(Ag, G, [T1, T2])",
        "'hello world'(x)",
    ],
)
def test_the_key_read_off_the_ast_is_the_key_of_the_compiled_head(head):
    from posplan.compiler.literals import head_key
    from posplan.compiler.lower import ClauseScope
    from posplan.dsl.parser import parse_goal

    node = parse_goal(head)
    assert head_key(node) == goal_key(ClauseScope().term(node))
