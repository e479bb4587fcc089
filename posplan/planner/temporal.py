"""A simple temporal network for the plan's orderings (paper §3.1, Table 6 step 2.2).

Step 2.2 of the paper's ``Plan`` procedure adds temporal goals such as ``T1 < T2``,
``T2 =< T3`` and ``T3 - T2 >= 0.5`` to the plan. They are bounded differences
``lo <= t_j - t_i <= hi`` between time points, in seconds, and together they form a simple
temporal network (Dechter, Meiri & Pearl 1991): consistent exactly when the distance graph,
with an edge ``i -> j`` of weight ``hi`` and ``j -> i`` of weight ``-lo`` per constraint, has no
negative cycle.

The network keeps the all-pairs shortest distances ``d[i][j]``, the tightest implied upper
bound on ``t_j - t_i``. Adding a constraint updates them in O(n^2) (the incremental
Floyd–Warshall step), or refuses the constraint and changes nothing. Every change is logged,
so :meth:`SimpleTemporalNetwork.undo` returns to a :meth:`~SimpleTemporalNetwork.mark` as the
planner backtracks chronologically.

Strict bounds (``t_i < t_j``) are exact, not an epsilon: a bound is a pair
``(value, -k)`` read as ``value - k·ε`` for an infinitesimal ``ε``, where ``k`` counts the
strict edges on its path, so a zero cycle through a strict edge is negative. Concrete
schedules replace ``ε`` by :data:`STRICT_GAP` seconds (less, when the network leaves less
room). Times are kept to the nanosecond (:data:`RESOLUTION`), so that 0.1 + 0.2 == 0.3 and a
cycle of durations closes exactly.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass
from itertools import count
from typing import NamedTuple

from posplan.errors import PosplanError

STRICT_GAP = 1e-3
"""Default separation [s] that concrete schedules give a strict ordering ``t_i < t_j``."""
RESOLUTION = 1e-9
"""Times and bounds are rounded to this [s]; finer differences are not represented."""
_DIGITS = 9
_INF = (math.inf, 0)
_ZERO = (0.0, 0)
_CELL, _POINT, _CONSTRAINT = 0, 1, 2
_Bound = tuple[float, int]  # (value, -k): value - k·ε, k strict edges on the path


class _Origin:
    """The start of the plan, time 0: the key of the origin point."""

    __slots__ = ()

    def __repr__(self) -> str:
        return "origin"


ORIGIN: Hashable = _Origin()
"""The origin's key; constrain against it to fix absolute times (``duration(ORIGIN, p, 2.0)``)."""


class TemporalError(PosplanError):
    """The temporal network was used wrongly (a bad bound, a stale mark, a duplicate point)."""


class UnknownTimePointError(TemporalError):
    """A constraint or query named a point the network does not hold."""

    def __init__(self, point: Hashable) -> None:
        self.point = point
        super().__init__(f"unknown time point {point!r}")


class Difference(NamedTuple):
    """The constraint ``lo <= t_j - t_i <= hi`` [s], ``<`` at an end marked strict.

    An infinite end is unbounded. The planner builds one, asks whether the network
    :meth:`~SimpleTemporalNetwork.entails` it or :meth:`~SimpleTemporalNetwork.would_be_consistent`
    with it, adds it with :meth:`~SimpleTemporalNetwork.add`, or asks for the
    :meth:`~SimpleTemporalNetwork.conflict` that refuses it.
    """

    i: Hashable
    j: Hashable
    lo: float = -math.inf
    hi: float = math.inf
    lo_strict: bool = False
    hi_strict: bool = False

    def __str__(self) -> str:
        lo, hi = self.lo + 0.0, self.hi + 0.0  # no "-0" in messages
        diff = f"{_name(self.j)} - {_name(self.i)}"
        if lo == hi:
            return f"{diff} == {lo:g}"
        low = f"{lo:g} {'<' if self.lo_strict else '<='} " if lo > -math.inf else ""
        high = f" {'<' if self.hi_strict else '<='} {hi:g}" if hi < math.inf else ""
        if low and not high:  # one-sided lower bounds read better as "t2 - t1 >= 0.5"
            return f"{diff} {'>' if self.lo_strict else '>='} {lo:g}"
        return f"{low}{diff}{high}" if low or high else f"{diff} unbounded"


@dataclass(frozen=True, slots=True)
class Conflict:
    """Why a constraint is refused: the bound on the same difference that already holds.

    ``str()`` gives the planner's explanation, e.g.
    ``t3 - t2 >= 1 already holds, so t3 - t2 <= 0.5 cannot``.
    """

    implied: Difference
    refused: Difference

    def __str__(self) -> str:
        return f"{self.implied} already holds, so {self.refused} cannot"


@dataclass(frozen=True, slots=True)
class Mark:
    """A point in the network's history to return to with :meth:`SimpleTemporalNetwork.undo`."""

    serial: int
    length: int


def _name(key: Hashable) -> str:
    return f"t{key}" if isinstance(key, int) and not isinstance(key, bool) else str(key)


def _add(a: _Bound, b: _Bound) -> _Bound:
    if a[0] == math.inf or b[0] == math.inf:
        return _INF
    return (round(a[0] + b[0], _DIGITS), a[1] + b[1])


def _seconds(value: float, what: str) -> float:
    value = float(value)
    if math.isnan(value):
        raise TemporalError(f"{what} is not a number")
    return round(value, _DIGITS)


class SimpleTemporalNetwork:
    """Time points [s] after an origin and bounded differences between them (paper §3.1,
    Table 6 step 2.2).

    Points are named by hashable keys; every point is at or after :data:`ORIGIN` (time 0).
    ``strict_gap`` [s] is the separation that :meth:`earliest` and :meth:`latest` give each
    strict bound.
    """

    def __init__(self, strict_gap: float = STRICT_GAP) -> None:
        if not strict_gap >= RESOLUTION:
            raise TemporalError(f"strict_gap must be at least {RESOLUTION} s, got {strict_gap}")
        self.strict_gap = round(float(strict_gap), _DIGITS)
        self._keys: list[Hashable] = [ORIGIN]
        self._index: dict[Hashable, int] = {ORIGIN: 0}
        self._d: list[list[_Bound]] = [[_ZERO]]
        self._constraints: list[Difference] = []
        self._log: list[tuple] = []
        self._marks: list[Mark] = []
        self._serial = count()
        self._gap: float | None = None  # the schedules' gap, found lazily

    # -- points -------------------------------------------------------------------------
    def add_point(self, key: Hashable) -> Hashable:
        """Add a time point, anywhere at or after the origin; returns ``key``."""
        if key in self._index:
            raise TemporalError(f"time point {key!r} already exists")
        p = len(self._keys)
        self._keys.append(key)
        self._index[key] = p
        for row in self._d:
            row.append(_INF)  # nothing bounds t_p from above yet
        # t_0 - t_p <= 0 and t_p - t_v <= t_0 - t_v: the origin's row, through the new edge.
        self._d.append([*self._d[0][:p], _ZERO])
        self._log.append((_POINT,))
        self._gap = None
        return key

    def __contains__(self, key: object) -> bool:
        return key in self._index

    def __len__(self) -> int:
        return len(self._keys) - 1

    @property
    def points(self) -> tuple[Hashable, ...]:
        """The points added, in order, without the origin."""
        return tuple(self._keys[1:])

    def _at(self, key: Hashable) -> int:
        try:
            return self._index[key]
        except (KeyError, TypeError):
            raise UnknownTimePointError(key) from None

    # -- constraints --------------------------------------------------------------------
    def _edges(self, c: Difference) -> tuple[int, int, _Bound, _Bound]:
        """The distance-graph edges ``i -> j`` (weight ``hi``) and ``j -> i`` (``-lo``) of ``c``."""
        a, b = self._at(c.i), self._at(c.j)
        lo, hi = _seconds(c.lo, "lower bound"), _seconds(c.hi, "upper bound")
        if lo > hi or (lo == hi and (c.lo_strict or c.hi_strict or math.isinf(lo))):
            raise TemporalError(f"empty range: {c}")
        up = _INF if hi == math.inf else (hi, -int(bool(c.hi_strict)))
        down = _INF if lo == -math.inf else (-lo, -int(bool(c.lo_strict)))
        return a, b, up, down

    def add(self, c: Difference) -> bool:
        """Add ``c``; False, leaving the network unchanged, when it contradicts what holds."""
        a, b, up, down = self._edges(c)
        if not self._fits(a, b, up, down):
            return False
        self._gap = None
        self._tighten(a, b, up)
        self._tighten(b, a, down)
        self._constraints.append(c)
        self._log.append((_CONSTRAINT,))
        return True

    def _fits(self, a: int, b: int, up: _Bound, down: _Bound) -> bool:
        # Closed and consistent so far: a new negative cycle must pass through a new edge, and a
        # simple cycle through both is the 2-cycle, which _edges has ruled out.
        return _add(self._d[b][a], up) >= _ZERO and _add(self._d[a][b], down) >= _ZERO

    def _tighten(self, a: int, b: int, w: _Bound) -> None:
        """The incremental Floyd–Warshall step for a consistent new edge ``a -> b``."""
        d, log = self._d, self._log
        if w >= d[a][b]:
            return  # already implied
        # d[u][a] and d[b][v] cannot change in this loop: that would need a negative cycle.
        into = [(u, row[a]) for u, row in enumerate(d) if row[a][0] != math.inf]
        out = [(v, x) for v, x in enumerate(d[b]) if x[0] != math.inf]
        for u, du in into:
            row, via = d[u], _add(du, w)
            for v, dv in out:
                c = (round(via[0] + dv[0], _DIGITS), via[1] + dv[1])
                if c < row[v]:
                    log.append((_CELL, u, v, row[v]))
                    row[v] = c

    def before(self, i: Hashable, j: Hashable, gap: float = 0.0, *, strict: bool = False) -> bool:
        """``t_i + gap <= t_j`` [s], or ``<`` when ``strict`` (the paper's ``T1 < T2``)."""
        return self.add(Difference(i, j, gap, lo_strict=strict))

    def equal(self, i: Hashable, j: Hashable) -> bool:
        """``t_i == t_j``."""
        return self.add(Difference(i, j, 0.0, 0.0))

    def duration(self, i: Hashable, j: Hashable, seconds: float) -> bool:
        """``t_j - t_i == seconds`` [s], e.g. an action from ``i`` to ``j``."""
        return self.add(Difference(i, j, seconds, seconds))

    def at_least(self, i: Hashable, j: Hashable, seconds: float) -> bool:
        """``t_j - t_i >= seconds`` [s] (the paper's ``T3 - T2 >= 0.5``)."""
        return self.add(Difference(i, j, seconds))

    def at_most(self, i: Hashable, j: Hashable, seconds: float) -> bool:
        """``t_j - t_i <= seconds`` [s]."""
        return self.add(Difference(i, j, hi=seconds))

    # -- queries ------------------------------------------------------------------------
    def would_be_consistent(self, c: Difference) -> bool:
        """Whether :meth:`add` would accept ``c``; changes nothing."""
        return self._fits(*self._edges(c))

    def entails(self, c: Difference) -> bool:
        """Whether ``c`` holds in every schedule already."""
        a, b, up, down = self._edges(c)
        return self._d[a][b] <= up and self._d[b][a] <= down

    def conflict(self, c: Difference) -> Conflict | None:
        """The implied bound that refuses ``c``, or None if ``c`` fits."""
        a, b, up, down = self._edges(c)
        low, high = self._d[b][a], self._d[a][b]  # t_i - t_j <= low, t_j - t_i <= high
        if _add(low, up) < _ZERO:
            implied = Difference(c.i, c.j, -low[0] + 0.0, lo_strict=low[1] < 0)
            return Conflict(implied, Difference(c.i, c.j, hi=c.hi, hi_strict=c.hi_strict))
        if _add(high, down) < _ZERO:
            implied = Difference(c.i, c.j, hi=high[0], hi_strict=high[1] < 0)
            return Conflict(implied, Difference(c.i, c.j, c.lo, lo_strict=c.lo_strict))
        return None

    def interval(self, i: Hashable, j: Hashable) -> Difference:
        """The tightest implied bounds on ``t_j - t_i`` [s]."""
        a, b = self._at(i), self._at(j)
        (hi, k_hi), (low, k_lo) = self._d[a][b], self._d[b][a]
        return Difference(i, j, -low + 0.0, hi, k_lo < 0, k_hi < 0)

    def bounds(self, key: Hashable) -> tuple[float, float]:
        """(earliest, latest) time of one point [s]; latest is ``inf`` when unbounded."""
        p, gap = self._at(key), self._schedule_gap()
        return self._earliest(p, gap), self._latest(p, gap)

    def earliest(self) -> dict[Hashable, float]:
        """The earliest schedule [s]: each point at its least possible time after the origin,
        strict bounds separated by ``strict_gap`` (or less, where the network leaves less room).
        """
        gap = self._schedule_gap()
        return {k: self._earliest(p, gap) for p, k in enumerate(self._keys) if p}

    def latest(self) -> dict[Hashable, float]:
        """The latest schedule [s], ``inf`` for points that nothing bounds from above."""
        gap = self._schedule_gap()
        return {k: self._latest(p, gap) for p, k in enumerate(self._keys) if p}

    def _earliest(self, p: int, gap: float) -> float:
        value, k = self._d[p][0]  # t_0 - t_p <= value + k·ε, k <= 0
        return round(-value - k * gap, _DIGITS) + 0.0

    def _latest(self, p: int, gap: float) -> float:
        value, k = self._d[0][p]
        return value if value == math.inf else round(value + k * gap, _DIGITS)

    def _schedule_gap(self) -> float:
        """The largest gap up to ``strict_gap``, halving, for which both schedules are valid."""
        if self._gap is None:
            gap = self.strict_gap
            while not self._valid(gap):
                if gap <= RESOLUTION:
                    raise TemporalError("strict bounds leave less than 1 ns between points")
                gap = max(round(gap / 2, _DIGITS), RESOLUTION)  # strictly smaller, on the grid
            self._gap = gap
        return self._gap

    def _valid(self, gap: float) -> bool:
        n, d = len(self._keys), self._d
        for at in (self._earliest, self._latest):
            s = [at(p, gap) for p in range(n)]
            # Points that nothing bounds from above have no latest time: skip their pairs.
            finite = [p for p in range(n) if s[p] != math.inf]
            for u in finite:
                for v in finite:
                    value, k = d[u][v]
                    diff = round(s[v] - s[u], _DIGITS)
                    if diff > value or (k and diff == value):
                        return False
        return True

    # -- backtracking -------------------------------------------------------------------
    def mark(self) -> Mark:
        """Remember the current state, to return to it with :meth:`undo`."""
        m = Mark(next(self._serial), len(self._log))
        self._marks.append(m)
        return m

    def undo(self, mark: Mark) -> None:
        """Return exactly to the state at ``mark``; marks taken after it become stale.

        ``mark`` stays valid, so one mark serves every alternative tried from it.
        """
        marks = self._marks
        k = len(marks) - 1
        while k >= 0 and marks[k] != mark:  # from the top: backtracking undoes recent marks
            k -= 1
        if k < 0:
            raise TemporalError("stale mark: the network was undone to before it")
        del marks[k + 1 :]
        log, d = self._log, self._d
        while len(log) > mark.length:
            entry = log.pop()
            if entry[0] == _CELL:
                d[entry[1]][entry[2]] = entry[3]
            elif entry[0] == _CONSTRAINT:
                self._constraints.pop()
            else:
                del self._index[self._keys.pop()]
                d.pop()
                for row in d:
                    row.pop()
        self._gap = None

    # -- explanations -------------------------------------------------------------------
    @property
    def constraints(self) -> tuple[Difference, ...]:
        """The constraints added, oldest first."""
        return tuple(self._constraints)

    def describe(self) -> str:
        """Each point's window after the origin [s], then the constraints added."""
        lines = []
        for key in self.points:
            lo, hi, lo_strict, hi_strict = self.interval(ORIGIN, key)[2:]
            close = ")" if hi_strict or hi == math.inf else "]"
            lines.append(f"{_name(key)} in {'(' if lo_strict else '['}{lo:g}, {hi:g}{close}")
        return "\n".join(lines + [str(c) for c in self._constraints])

    def __repr__(self) -> str:
        return (
            f"SimpleTemporalNetwork({len(self)} points, {len(self._constraints)} constraints, "
            f"strict_gap={self.strict_gap:g})"
        )
