"""The simple temporal network against a from-scratch recomputation: incremental closure
and undo compared with Floyd–Warshall in exact fractions (paper §3.1, Table 6 step 2.2)."""

from __future__ import annotations

import math
from fractions import Fraction

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from posplan.planner.temporal import ORIGIN, Difference, SimpleTemporalNetwork

INF = math.inf


# -- property test against a from-scratch recomputation --------------------------------------

# Bounds as flags, not counts, and exact fractions: (value, 0) is strict, (value, 1) is not.
RefBound = tuple[object, int]


def reference(n: int, constraints) -> list[list[RefBound]] | None:
    """Floyd–Warshall over the distance graph of points 0..n; None when inconsistent."""
    d = [[(Fraction(0), 1) if u == v else (INF, 1) for v in range(n + 1)] for u in range(n + 1)]
    edges = [(v, 0, (Fraction(0), 1)) for v in range(1, n + 1)]
    for i, j, lo, hi, lo_strict, hi_strict in constraints:
        edges.append((i, j, (hi, 0 if hi_strict else 1)))
        edges.append((j, i, (-lo, 0 if lo_strict else 1)))
    for u, v, w in edges:
        d[u][v] = min(d[u][v], w)
    for k in range(n + 1):
        for u in range(n + 1):
            for v in range(n + 1):
                a, b = d[u][k], d[k][v]
                if a[0] != INF and b[0] != INF:
                    d[u][v] = min(d[u][v], (a[0] + b[0], min(a[1], b[1])))
    if any(d[u][u] < (0, 1) for u in range(n + 1)):
        return None
    return d


def tenths(x: int | None, sign: int) -> Fraction | float:
    return sign * INF if x is None else Fraction(x, 10)


# Small bounds often, so that paths tie and strict edges decide.
bound = st.one_of(st.none(), st.integers(-2, 2), st.integers(-15, 15))
index = st.integers(0, 9)
add = st.tuples(st.just("add"), index, index, bound, bound, st.booleans(), st.booleans())
ops = st.lists(
    st.one_of(st.just(("point",)), add, st.just(("mark",)), st.tuples(st.just("undo"), index)),
    max_size=40,
)
# The same examples on every run, no example database: steady and quick.
STEADY = settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def assert_matches(net: SimpleTemporalNetwork, n: int, constraints) -> None:
    ref = reference(n, constraints)
    assert ref is not None
    keys = [ORIGIN, *range(1, n + 1)]
    for u in range(n + 1):
        for v in range(n + 1):
            (hi, hi_flag), (low, lo_flag) = ref[u][v], ref[v][u]
            want = Difference(keys[u], keys[v], float(-low), float(hi), not lo_flag, not hi_flag)
            assert net.interval(keys[u], keys[v]) == want
    # The earliest schedule meets every constraint, each point at its least time.
    t = {ORIGIN: 0.0, **net.earliest()}
    for i, j, lo, hi, lo_strict, hi_strict in constraints:
        diff = Fraction(repr(round(t[keys[j]] - t[keys[i]], 9)))  # exact tenths
        assert (diff > lo) if lo_strict else (diff >= lo)
        assert (diff < hi) if hi_strict else (diff <= hi)
    for p in range(1, n + 1):
        low, lo_flag = ref[p][0]
        assert t[p] > -low if not lo_flag else t[p] == float(-low)


@STEADY
@given(ops)
def test_incremental_closure_and_undo_match_recomputation(operations):
    net = SimpleTemporalNetwork()
    n, constraints, marks = 0, [], []
    for op in operations:
        if op[0] == "point":
            n += 1
            net.add_point(n)
        elif op[0] == "mark":
            marks.append((net.mark(), n, list(constraints)))
        elif op[0] == "undo" and marks:
            k = op[1] % len(marks)
            mark, n, saved = marks[k]
            del marks[k + 1 :]
            constraints = list(saved)
            net.undo(mark)
        elif op[0] == "add":
            _, a, b, x, y, lo_strict, hi_strict = op
            i, j = a % (n + 1), b % (n + 1)
            lo, hi = tenths(x, -1), tenths(y, 1)
            if x is not None and y is not None and lo > hi:
                lo, hi = hi, lo
            lo_strict, hi_strict = lo_strict and lo != -INF, hi_strict and hi != INF
            if lo == hi:
                lo_strict = hi_strict = False
            c = (i, j, lo, hi, lo_strict, hi_strict)
            key = [ORIGIN, *range(1, n + 1)]
            diff = Difference(key[i], key[j], float(lo), float(hi), lo_strict, hi_strict)
            expected = reference(n, [*constraints, c]) is not None
            assert net.would_be_consistent(diff) == expected
            assert (net.conflict(diff) is None) == expected
            assert net.add(diff) == expected
            if expected:
                constraints.append(c)
                assert net.entails(diff)
        assert_matches(net, n, constraints)
