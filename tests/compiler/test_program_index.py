"""The Program's index: first-argument look-up, alternatives in comfort order (paper §2.2
rule 6), and agent profiles that change that order (§4)."""

from __future__ import annotations

import pytest
from helpers.compiled import compile_, part

from posplan.compiler.compile import check_rules
from posplan.compiler.profiles import apply_profiles
from posplan.compiler.program import Adjustment
from posplan.compiler.terms import NIL, Str, Struct, Var, make_list
from posplan.errors import UsageError

# --- the index -----------------------------------------------------------------------------

INDEX_TEXT = """no prelude.
f(a, 1).
f(1, 2).
f(g(x), 3).
f(X, 4) :- X = b.
f(a, 5).
f(1.0, 6).
f("a", 7).
f([], 8).
f([x], 9).
"""


def second_args(clauses):
    return [c.head.args[1] for c in clauses]


@pytest.mark.parametrize(
    ("first", "expected"),
    [
        ("a", [1, 4, 5]),
        (1, [2, 4]),
        (1.0, [4, 6]),
        (Struct("g", (Var(0),)), [3, 4]),
        (Struct("g", (Var(0), Var(1))), [4]),
        ("zzz", [4]),
        (Str("a"), [4, 7]),
        (NIL, [4, 8]),
        (make_list(["y"]), [4, 9]),
        (Var(0), [1, 2, 3, 4, 5, 6, 7, 8, 9]),
    ],
)
def test_first_argument_indexing(first, expected):
    p = compile_(INDEX_TEXT)
    assert second_args(p.candidates(Struct("f", (first, Var(1))))) == expected


def test_index_entries_and_unknown_keys():
    p = compile_(INDEX_TEXT)
    entry = p.index["f/2"]
    assert entry.clauses == tuple(range(9))
    assert entry.var_first == (3,)
    assert entry.by_first["a:a"] == (0, 3, 4)
    assert entry.by_first["n:1"] == (1, 3)
    assert entry.by_first["f:g/1"] == (2, 3)
    assert p.candidates(Struct("f", ("a",))) == ()
    assert p.candidates(Struct("nope", ("a", "b"))) == ()
    assert p.defines("f/2") and not p.defines("f/1")


RANKED = """
rule stand_reach [comfort = 3]:
    achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
rule bend_reach [comfort = 1, tags = [bending]]:
    happen(move(Ag, Ag.waist, Ag.right_hand, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
rule squat_reach [comfort = 2, tags = [bending, squatting]]:
    happen(move(Ag, Ag.toes, Ag.right_hand, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
profile weak-waist: bending + 10.
profile stiff: squat_reach = 0.5, stand_reach - 1.
profile lazy [doc = "avoids squatting"]: squatting + 4.
"""

HAND_GOAL = Struct(
    "achieve",
    (Var(0), Struct("positioned-at", (part(Var(0), "right_hand"), Var(1))), Var(2)),
)


def ranked(program):
    return [(c.name, c.comfort) for c in program.candidates(HAND_GOAL)]


def test_comfort_order():
    p = compile_(RANKED)
    assert ranked(p) == [("bend_reach", 1.0), ("squat_reach", 2.0), ("stand_reach", 3.0)]
    assert {c.key for c in p.clauses} == {"achieve:positioned-at/2"}
    assert [c.comfort for c in p.clauses] == [3.0, 1.0, 2.0]


def test_equal_costs_keep_source_order():
    p = compile_(
        "no prelude.\n"
        "rule c [comfort = 1]: g(X) => achieve(a, at(X), T).\n"
        "rule a [comfort = 1]: g(X) => achieve(a, at(X), T).\n"
        "rule b [comfort = 0.5]: g(X) => achieve(a, at(X), T).\n"
        "rule d [comfort = 1]: g(X) => achieve(a, at(X), T).\n"
        "g(1).\n".replace("T)", "[T, T])")
    )
    goal = Struct("achieve", ("a", Struct("at", (Var(0),)), Var(1)))
    assert [c.name for c in p.candidates(goal)] == ["b", "c", "a", "d"]


def test_profile_pushes_tagged_rules_back():
    p = compile_(RANKED)
    weak = apply_profiles(p, ("weak-waist",))
    assert ranked(weak) == [("stand_reach", 3.0), ("bend_reach", 11.0), ("squat_reach", 12.0)]
    assert weak.profile_names == ("weak-waist",)
    # The original is unchanged: programs are immutable.
    assert ranked(p)[0] == ("bend_reach", 1.0) and p.profile_names == ()


def test_profiles_set_subtract_and_apply_in_order():
    p = compile_(RANKED)
    assert ranked(apply_profiles(p, ("stiff",))) == [
        ("squat_reach", 0.5),
        ("bend_reach", 1.0),
        ("stand_reach", 2.0),
    ]
    # `stiff` sets squat_reach to 0.5, then weak-waist adds 10 to both bending rules.
    both = apply_profiles(p, ("stiff", "weak-waist"))
    assert ranked(both) == [("stand_reach", 2.0), ("squat_reach", 10.5), ("bend_reach", 11.0)]
    # The other way round, `= 0.5` overrides the earlier `+ 10`.
    other = apply_profiles(p, ("weak-waist", "stiff"))
    assert ranked(other) == [("squat_reach", 0.5), ("stand_reach", 2.0), ("bend_reach", 11.0)]
    assert other.profile_names == ("weak-waist", "stiff")


def test_unknown_profile_is_a_usage_error():
    p = compile_(RANKED)
    with pytest.raises(UsageError, match=r"unknown profile `weak-knees`") as info:
        apply_profiles(p, ("weak-knees",))
    assert "lazy, stiff, weak-waist" in str(info.value)
    assert info.value.exit_code == 2


def test_profiles_in_program():
    p = compile_(RANKED)
    assert set(p.profiles) == {"weak-waist", "stiff", "lazy"}
    assert p.profiles["weak-waist"].adjustments == (Adjustment("bending", "+", 10.0),)
    assert p.profiles["stiff"].adjustments == (
        Adjustment("squat_reach", "=", 0.5),
        Adjustment("stand_reach", "-", 1.0),
    )
    assert p.profiles["lazy"].meta == (("doc", Str("avoids squatting")),)
    assert p.profiles["lazy"].origin.line == 13
    assert p.clause_named("squat_reach").tags == ("bending", "squatting")


def test_profile_with_unknown_target_is_an_error():
    result = check_rules(
        texts=[("t.rules", RANKED + "profile odd: bendng + 1.\n")], use_cache=False
    )
    assert result.program is None
    [err] = result.errors
    assert (err.code, err.line, err.column) == ("unknown-target", 14, 14)
    assert "bendng" in err.message and "bending" in (err.hint or "")
