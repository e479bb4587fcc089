"""Time points and temporal orderings (paper §3.1, Table 6 steps 2.2 and 2.4).

A time variable of the rules (``T1``) is bound, when the planner first needs it, to a new
*time constant*: the run-time term ``('$t', n)``, which is point ``n`` of the plan's simple
temporal network. An ordering literal (``T1 < T2``, ``T3 - T2 >= 0.5``, ``T2 =< T1 + 2``)
is read as a linear expression over such points and becomes one bounded difference
``lo <= t_j - t_i <= hi`` in seconds.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

from posplan.engine.arith import EvalError, evaluate
from posplan.engine.runtime import Ref, RTerm, deref
from posplan.planner.temporal import ORIGIN, Difference, SimpleTemporalNetwork

TIME = "$t"


class OrderingError(Exception):
    """An ordering the network cannot represent (not a difference of two time points)."""


def is_time(t: RTerm) -> bool:
    return type(t) is tuple and len(t) == 2 and t[0] == TIME


class Clock:
    """Allocates time points in one network, binding variables to them on the trail."""

    def __init__(self, stn: SimpleTemporalNetwork, push: Callable[[Ref], None]) -> None:
        self.stn = stn
        self._push = push
        self._next = 0

    def point(self, t: RTerm) -> RTerm:
        """The time point ``t`` is or is bound to; an unbound variable gets a new one
        (at or after the origin; the network keeps every point there).
        """
        t = deref(t)
        if type(t) is Ref:
            n = self._next
            self._next += 1
            key = self.stn.add_point(n)
            point = (TIME, key)
            t.val = point
            self._push(t)
            return point
        if not is_time(t):
            raise OrderingError(f"{t!r} is not a time point")
        return t

    def new_point(self) -> RTerm:
        return self.point(Ref())

    @staticmethod
    def key(point: RTerm) -> Hashable:
        return point[1]


def linear(t: RTerm, clock: Clock, sign: float, out: dict[Hashable, float]) -> float:
    """Add ``sign`` times expression ``t`` to the coefficients ``out`` (point -> coef);
    return its constant part in seconds. Unbound variables become new points.
    """
    t = deref(t)
    if type(t) is Ref or is_time(t):
        key = Clock.key(clock.point(t))
        out[key] = out.get(key, 0.0) + sign
        return 0.0
    if type(t) is tuple and len(t) == 3 and t[0] in ("+", "-"):
        c = linear(t[1], clock, sign, out)
        return c + linear(t[2], clock, sign if t[0] == "+" else -sign, out)
    if type(t) is tuple and len(t) == 2 and t[0] == "-":
        return linear(t[1], clock, -sign, out)
    try:
        return sign * float(evaluate(t))
    except EvalError as e:
        raise OrderingError(f"{e.message} in a temporal ordering") from None


def ordering(op: str, left: RTerm, right: RTerm, clock: Clock) -> Difference:
    """The bounded difference that ``left op right`` states."""
    coefs: dict[Hashable, float] = {}
    const = linear(left, clock, 1.0, coefs) + linear(right, clock, -1.0, coefs)
    terms = {k: c for k, c in coefs.items() if c != 0}
    plus = [k for k, c in terms.items() if c == 1]
    minus = [k for k, c in terms.items() if c == -1]
    if len(plus) + len(minus) != len(terms) or len(plus) > 1 or len(minus) > 1:
        raise OrderingError(
            "an ordering compares two time points, with constants (`T2 - T1 >= 0.5`)"
        )
    # left - right = t_j - t_i + const, with j the positive point, i the negative one.
    j = plus[0] if plus else ORIGIN
    i = minus[0] if minus else ORIGIN
    bound = -const  # the relation holds between t_j - t_i and -const
    if op == "<":
        return Difference(i, j, hi=bound, hi_strict=True)
    if op == "=<":
        return Difference(i, j, hi=bound)
    if op == ">":
        return Difference(i, j, lo=bound, lo_strict=True)
    if op == ">=":
        return Difference(i, j, lo=bound)
    if op in ("=", "=:="):
        return Difference(i, j, lo=bound, hi=bound)
    raise OrderingError(f"`{op}` is not an ordering")
