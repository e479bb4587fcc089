"""Arithmetic for ``is/2`` and the comparisons, with SWI-Prolog's semantics (paper §2.3:
orderings and physical constraints compare numbers; the Horn part computes with them).

Integers are unbounded, ``//`` truncates toward zero, ``mod`` takes the divisor's sign and
``rem`` the dividend's, ``/`` of two integers is an integer when exact; an unbound operand
or a non-number is an :class:`EvalError` that names the culprit.
"""

from __future__ import annotations

import math

from posplan.engine.runtime import Ref, RTerm, deref


class EvalError(Exception):
    """An arithmetic error; ``kind`` is Prolog's error term name (``instantiation_error``,
    ``type_error``, ``evaluation_error``), ``message`` says what to fix.
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind
        self.message = message


def _int_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def _divide(a: int | float, b: int | float) -> int | float:
    if b == 0:
        raise EvalError("evaluation_error", "division by zero")
    if type(a) is int and type(b) is int:
        if a % b == 0:
            return _int_div(a, b)
    return a / b


def _need_ints(name: str, a: int | float, b: int | float) -> None:
    if type(a) is not int or type(b) is not int:
        raise EvalError("type_error", f"`{name}` needs integers, got {a!r} and {b!r}")


def _mod(a: int | float, b: int | float) -> int:
    _need_ints("mod", a, b)
    if b == 0:
        raise EvalError("evaluation_error", "division by zero in `mod`")
    return a % b


def _rem(a: int | float, b: int | float) -> int:
    _need_ints("rem", a, b)
    if b == 0:
        raise EvalError("evaluation_error", "division by zero in `rem`")
    return a - _int_div(a, b) * b


def _floordiv(a: int | float, b: int | float) -> int:
    _need_ints("//", a, b)
    if b == 0:
        raise EvalError("evaluation_error", "division by zero in `//`")
    return _int_div(a, b)


#: The largest integer power computed, in bits (a few megabytes); SWI-Prolog stops at its
#: stack limit in much the same place, with a resource error.
MAX_POWER_BITS = 1 << 24


def _int_power(a: int, b: int) -> int:
    if b > 1 and abs(a) > 1 and (abs(a).bit_length() - 1) * b > MAX_POWER_BITS:
        raise EvalError("resource_error", f"`{a} ** {b}` is too large an integer to compute")
    return a**b


def _power_caret(a: int | float, b: int | float) -> int | float | complex:
    if type(a) is int and type(b) is int:
        if b < 0:
            if a in (1, -1):
                return a**b if a == 1 else (1 if b % 2 == 0 else -1)
            if a == 0:
                raise EvalError("evaluation_error", f"`{a} ^ {b}`: division by zero")
            return float(a) ** b  # SWI-Prolog 9 (without rationals): 2 ^ -1 =:= 0.5
        return _int_power(a, b)
    return float(a) ** float(b)


def _power_star(a: int | float, b: int | float) -> int | float | complex:
    if type(a) is int and type(b) is int:
        return _int_power(a, b) if b >= 0 else float(a) ** b
    return float(a) ** float(b)


def _checked_float(x: float) -> float:
    if x - x != 0:  # inf - inf and nan - nan are nan; a finite x gives 0
        raise EvalError("evaluation_error", "float overflow or undefined result")
    return x


def check_float(x: int | float) -> int | float:
    """The result of inline arithmetic (``+ - *``, see codegen), checked like the rest."""
    if type(x) is float and x - x != 0:
        raise EvalError("evaluation_error", "float overflow")
    return x


BINARY = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": _divide,
    "//": _floordiv,
    "mod": _mod,
    "rem": _rem,
    # Equal values of mixed types: SWI-Prolog answers the float, for min and for max.
    "min": lambda a, b: a if (a < b or (a == b and type(a) is float)) else b,
    "max": lambda a, b: a if (a > b or (a == b and type(a) is float)) else b,
    "^": _power_caret,
    "**": _power_star,
    ">>": lambda a, b: _on_ints(">>", a, b) and a >> b,
    "<<": lambda a, b: _on_ints("<<", a, b) and a << b,
    "/\\": lambda a, b: _on_ints("/\\", a, b) and a & b,
    "\\/": lambda a, b: _on_ints("\\/", a, b) and a | b,
    "xor": lambda a, b: _on_ints("xor", a, b) and a ^ b,
    "atan2": lambda a, b: math.atan2(a, b),
    "atan": lambda a, b: math.atan2(a, b),
}

UNARY = {
    "-": lambda a: -a,
    "+": lambda a: a,
    "abs": abs,
    "sign": lambda a: (
        (a > 0) - (a < 0) if type(a) is int else (math.copysign(1.0, a) if a else 0.0)
    ),
    "sqrt": lambda a: _real(math.sqrt, a),
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "asin": lambda a: _real(math.asin, a),
    "acos": lambda a: _real(math.acos, a),
    "atan": math.atan,
    "exp": math.exp,
    "log": lambda a: _real(math.log, a),
    "float": float,
    "integer": lambda a: a if type(a) is int else int(math.copysign(math.floor(abs(a) + 0.5), a)),
    "float_integer_part": lambda a: float(math.trunc(a)),
    "float_fractional_part": lambda a: a - math.trunc(a),
    "truncate": lambda a: math.trunc(a),
    "floor": lambda a: math.floor(a),
    "ceiling": lambda a: math.ceil(a),
    "round": lambda a: a if type(a) is int else int(math.copysign(math.floor(abs(a) + 0.5), a)),
    "\\": lambda a: _on_ints("\\", a, 0) and ~a,
}

CONSTANTS = {
    "pi": math.pi,
    "e": math.e,
    "inf": math.inf,
    "nan": math.nan,
    "max_tagged_integer": (1 << 60) - 1,
}


def _real(fn, a: int | float) -> float:
    try:
        return fn(a)
    except ValueError:
        raise EvalError("evaluation_error", f"undefined: {fn.__name__}({a!r})") from None


def _on_ints(name: str, a: int | float, b: int | float) -> bool:
    """True for two integers (so ``and`` goes on to the operation), else a type error."""
    _need_ints(name, a, b)
    return True


def evaluate(t: RTerm) -> int | float:
    """The value of arithmetic expression ``t`` (a run-time term)."""
    t = deref(t)
    tt = type(t)
    if tt is int or tt is float:
        return t
    if tt is tuple:
        name = t[0]
        fn = BINARY.get(name) if len(t) == 3 else UNARY.get(name) if len(t) == 2 else None
        if fn is None:
            raise EvalError("type_error", f"`{name}/{len(t) - 1}` is not an arithmetic function")
        args = [evaluate(a) for a in t[1:]]
        try:
            result = fn(*args)
        except ZeroDivisionError:
            raise EvalError("evaluation_error", f"division by zero in `{name}`") from None
        except OverflowError:
            raise EvalError("evaluation_error", f"float overflow in `{name}`") from None
        except ValueError:
            raise EvalError("evaluation_error", f"`{name}` is undefined here") from None
        tr = type(result)
        if tr is float:
            return _checked_float(result)
        if tr is complex:
            raise EvalError("evaluation_error", f"`{name}` is undefined here (not a real)")
        return result
    if tt is Ref:
        raise EvalError(
            "instantiation_error",
            "an unbound variable in an arithmetic expression",
        )
    if tt is str:
        if t in CONSTANTS:
            return CONSTANTS[t]
        if t == "[]":
            raise EvalError("type_error", "`[]` is not a number")
        raise EvalError("type_error", f"`{t}` is not a number or an arithmetic constant")
    raise EvalError("type_error", f"{t!r} is not a number")


def compare_numbers(op: str, a: RTerm, b: RTerm) -> bool:
    """``a op b`` for the arithmetic comparisons ``< =< > >= =:= =\\=``."""
    x, y = evaluate(a), evaluate(b)
    if op == "<":
        return x < y
    if op == "=<":
        return x <= y
    if op == ">":
        return x > y
    if op == ">=":
        return x >= y
    if op == "=:=":
        return x == y
    return x != y
