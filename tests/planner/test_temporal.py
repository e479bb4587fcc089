"""The simple temporal network of the plan's orderings (paper §3.1, Table 6 step 2.2)."""

from __future__ import annotations

import math

import pytest

from posplan.errors import PosplanError
from posplan.planner.temporal import (
    ORIGIN,
    STRICT_GAP,
    Difference,
    SimpleTemporalNetwork,
    TemporalError,
    UnknownTimePointError,
)

INF = math.inf


def network(*points, **kwargs) -> SimpleTemporalNetwork:
    net = SimpleTemporalNetwork(**kwargs)
    for p in points:
        net.add_point(p)
    return net


def snapshot(net: SimpleTemporalNetwork):
    """Everything observable about a network's state."""
    keys = [ORIGIN, *net.points]
    pairs = {(i, j): net.interval(i, j) for i in keys for j in keys}
    return net.points, net.constraints, pairs, net.earliest(), net.latest()


# -- consistency -----------------------------------------------------------------------------


def test_chain_of_orderings_is_consistent_and_transitive():
    net = network(1, 2, 3, 4)
    assert net.before(1, 2) and net.before(2, 3, gap=0.5) and net.before(3, 4, strict=True)
    assert net.entails(Difference(1, 4, 0.5, lo_strict=True))
    assert not net.entails(Difference(1, 4, 0.6))
    assert net.interval(1, 4) == Difference(1, 4, 0.5, INF, True, False)
    assert net.interval(4, 1) == Difference(4, 1, -INF, -0.5, False, True)


def test_strict_negative_cycle_is_refused():
    net = network(1, 2, 3)
    assert net.before(1, 2, strict=True)
    assert net.before(2, 3, strict=True)
    before = snapshot(net)
    assert not net.before(3, 1, strict=True)
    assert snapshot(net) == before


def test_non_strict_zero_cycle_makes_points_equal():
    net = network(1, 2)
    assert net.before(1, 2) and net.before(2, 1)
    assert net.entails(Difference(1, 2, 0.0, 0.0))
    assert net.interval(1, 2) == Difference(1, 2, 0.0, 0.0, False, False)
    assert net.at_least(ORIGIN, 2, 1.5)
    assert net.earliest() == {1: 1.5, 2: 1.5}


@pytest.mark.parametrize(
    "cycle",
    [
        [(1, 2, True), (2, 1, False)],
        [(1, 2, True), (2, 3, False), (3, 1, False)],
        [(1, 2, False), (2, 3, False), (3, 1, True)],
    ],
)
def test_zero_cycle_through_a_strict_edge_is_inconsistent(cycle):
    net = network(1, 2, 3)
    *first, last = cycle
    for i, j, strict in first:
        assert net.before(i, j, strict=strict)
    assert not net.would_be_consistent(Difference(last[0], last[1], 0.0, lo_strict=last[2]))
    assert not net.before(*last[:2], strict=last[2])
    # The same cycle without the strict edge is fine.
    plain = network(1, 2, 3)
    assert all(plain.before(i, j) for i, j, _ in cycle)


def test_bounded_differences_intersect():
    net = network(1, 2)
    assert net.add(Difference(1, 2, 0.5, 1.0))
    assert net.at_least(1, 2, 0.8)
    assert net.interval(1, 2) == Difference(1, 2, 0.8, 1.0)
    assert net.at_most(1, 2, 0.9)
    assert net.interval(1, 2) == Difference(1, 2, 0.8, 0.9)
    assert not net.at_most(1, 2, 0.7)
    assert not net.add(Difference(1, 2, 0.9, 1.0, lo_strict=True))
    assert net.add(Difference(1, 2, 0.9, 1.0))  # the closed end still meets
    assert net.interval(1, 2) == Difference(1, 2, 0.9, 0.9)


def test_durations_close_exactly_despite_binary_fractions():
    net = network(1, 2, 3)
    assert net.duration(1, 2, 0.1) and net.duration(2, 3, 0.2)
    assert net.entails(Difference(1, 3, 0.3, 0.3))
    assert net.duration(1, 3, 0.3)
    assert net.duration(3, 1, -0.3)
    assert not net.duration(1, 3, 0.3000001)


def test_refused_constraint_leaves_network_unchanged():
    net = network(1, 2, 3)
    net.duration(1, 2, 1.0)
    net.at_least(2, 3, 0.5)
    before = snapshot(net)
    assert not net.add(Difference(1, 3, hi=1.4))
    assert not net.at_most(ORIGIN, 3, 1.2)
    assert snapshot(net) == before
    assert net.constraints == before[1]


def test_queries_change_nothing():
    net = network(1, 2)
    net.before(1, 2, gap=1.0)
    before = snapshot(net)
    assert net.would_be_consistent(Difference(1, 2, hi=1.0))
    assert not net.would_be_consistent(Difference(1, 2, hi=1.0, hi_strict=True))
    assert not net.entails(Difference(1, 2, hi=5.0))
    assert net.conflict(Difference(1, 2, hi=0.5)) is not None
    assert snapshot(net) == before


# -- schedules -------------------------------------------------------------------------------


def test_earliest_schedule_of_actions_in_sequence():
    # Three actions of 1.0, 0.8 and 0.5 s, one after the other, from the start of the plan.
    net = network(*range(6))
    for start, end, seconds in [(0, 1, 1.0), (2, 3, 0.8), (4, 5, 0.5)]:
        assert net.duration(start, end, seconds)
    assert net.before(1, 2) and net.before(3, 4)
    starts = {k: v for k, v in net.earliest().items() if k in (0, 2, 4, 5)}
    assert starts == {0: 0.0, 2: 1.0, 4: 1.8, 5: 2.3}
    assert net.bounds(4) == (1.8, INF)


def test_strict_orderings_are_separated_by_the_gap():
    net = network(1, 2, 3)
    net.before(1, 2, strict=True)
    net.before(2, 3, strict=True)
    assert net.earliest() == {1: 0.0, 2: STRICT_GAP, 3: 2 * STRICT_GAP}
    wide = network(1, 2, strict_gap=0.25)
    wide.before(1, 2, strict=True)
    assert wide.earliest() == {1: 0.0, 2: 0.25}


def test_paper_table6_orderings():
    # T1 < T2, T2 =< T3, T3 - T2 >= 0.5 (paper §3.1, Table 6 step 2.2).
    net = network("T1", "T2", "T3")
    assert net.before("T1", "T2", strict=True)
    assert net.before("T2", "T3")
    assert net.at_least("T2", "T3", 0.5)
    assert net.earliest() == {"T1": 0.0, "T2": 0.001, "T3": 0.501}


def test_gap_shrinks_when_the_network_leaves_less_room():
    net = network(1, 2, 3)
    net.before(1, 2, strict=True)
    net.before(2, 3, strict=True)
    assert net.earliest() == {1: 0.0, 2: 0.001, 3: 0.002}
    mark = net.mark()
    net.at_most(1, 3, 0.0005)
    t = net.earliest()
    assert t[1] < t[2] < t[3] <= t[1] + 0.0005
    net.undo(mark)
    assert net.earliest() == {1: 0.0, 2: 0.001, 3: 0.002}


def test_gap_shrinks_below_an_open_upper_bound():
    net = network(1, 2)
    assert net.add(Difference(1, 2, 0.0, 0.001, lo_strict=True, hi_strict=True))
    t = net.earliest()
    assert 0.0 < t[2] - t[1] < 0.001


def test_strict_chain_added_out_of_order_counts_every_strict_edge():
    net = network(1, 2, 3, 4)
    assert net.before(1, 2, strict=True) and net.before(3, 4, strict=True)
    assert net.before(2, 3, strict=True)  # joins the two halves: t4 is three gaps after t1
    assert net.earliest() == {1: 0.0, 2: 0.001, 3: 0.002, 4: 0.003}
    assert net.latest() == {1: INF, 2: INF, 3: INF, 4: INF}
    net.at_most(ORIGIN, 4, 1.0)
    assert net.latest() == {1: 0.997, 2: 0.998, 3: 0.999, 4: 1.0}


def test_strict_bounds_finer_than_the_resolution_cannot_be_scheduled():
    net = network(1, 2, 3)
    net.before(1, 2, strict=True)
    net.before(2, 3, strict=True)
    assert net.at_most(1, 3, 1e-9)  # consistent, but only with gaps below a nanosecond
    with pytest.raises(TemporalError, match="less than 1 ns"):
        net.earliest()


def test_latest_schedule_and_bounds():
    net = network(1, 2)
    net.at_most(ORIGIN, 2, 3.0)
    net.before(1, 2, gap=1.0, strict=True)
    assert net.latest() == {1: 2.0 - STRICT_GAP, 2: 3.0}
    assert net.bounds(1) == (0.0, 2.0 - STRICT_GAP)
    assert net.bounds(2) == (1.0 + STRICT_GAP, 3.0)
    assert network(7).latest() == {7: INF}


# -- backtracking ----------------------------------------------------------------------------


def test_undo_restores_state_at_mark_including_points():
    net = network(1, 2)
    net.before(1, 2, gap=1.0)
    at_mark = snapshot(net)
    mark = net.mark()
    net.add_point(3)
    net.duration(2, 3, 2.0)
    net.at_most(ORIGIN, 3, 4.0)
    assert net.bounds(1) == (0.0, 1.0)
    net.undo(mark)
    assert snapshot(net) == at_mark
    assert 3 not in net
    # The mark serves the next alternative too.
    net.at_least(ORIGIN, 1, 5.0)
    net.undo(mark)
    assert snapshot(net) == at_mark


def test_marks_after_an_undone_mark_are_stale():
    net = network(1)
    outer = net.mark()
    net.add_point(2)
    inner = net.mark()
    net.undo(outer)
    with pytest.raises(TemporalError, match="stale mark"):
        net.undo(inner)
    net.undo(outer)  # still valid


# -- misuse and explanations -----------------------------------------------------------------


def test_misuse_raises_posplan_errors():
    net = network(1)
    with pytest.raises(UnknownTimePointError) as err:
        net.before(1, 9)
    assert err.value.point == 9 and "unknown time point 9" in str(err.value)
    assert isinstance(err.value, PosplanError)
    with pytest.raises(UnknownTimePointError):
        net.interval([1], 1)
    with pytest.raises(TemporalError, match="already exists"):
        net.add_point(1)
    with pytest.raises(TemporalError, match="empty range"):
        net.add(Difference(1, ORIGIN, 2.0, 1.0))
    with pytest.raises(TemporalError, match="empty range"):
        net.add(Difference(1, ORIGIN, 1.0, 1.0, hi_strict=True))
    with pytest.raises(TemporalError, match="not a number"):
        net.at_least(1, ORIGIN, math.nan)
    with pytest.raises(TemporalError, match="strict_gap"):
        SimpleTemporalNetwork(strict_gap=0.0)


def test_conflict_names_the_implied_bound():
    net = network(2, 3)
    net.at_least(2, 3, 1.0)
    conflict = net.conflict(Difference(2, 3, hi=0.5))
    assert conflict is not None
    assert conflict.implied == Difference(2, 3, 1.0)
    assert str(conflict) == "t3 - t2 >= 1 already holds, so t3 - t2 <= 0.5 cannot"
    net.before(3, ORIGIN, gap=-4.0, strict=True)  # t3 < 4 s
    assert str(net.conflict(Difference(ORIGIN, 3, 4.0))) == (
        "t3 - origin < 4 already holds, so t3 - origin >= 4 cannot"
    )
    assert net.conflict(Difference(2, 3, 0.5, 3.0)) is None


def test_describe_and_repr():
    net = network(1, 2)
    net.before(1, 2, strict=True)
    net.add(Difference(ORIGIN, 2, 1.0, 2.5))
    assert net.describe().splitlines() == [
        "t1 in [0, 2.5)",
        "t2 in [1, 2.5]",
        "t2 - t1 > 0",
        "1 <= t2 - origin <= 2.5",
    ]
    assert repr(net) == "SimpleTemporalNetwork(2 points, 2 constraints, strict_gap=0.001)"
