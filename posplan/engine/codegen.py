"""Compiling the pure Horn part of a program into specialised Python (paper §3.1: goal
reduction is resolution; this makes it fast enough to run inside the planner).

Each predicate becomes one generator function that yields once per solution. Its clauses
are inlined in comfort order, dispatched on the first argument; a head is matched by
straight-line code (a variable's first occurrence is a plain assignment, a structure is taken
apart or, against an unbound argument, built), body goals are nested ``for`` loops and the
last goal is a ``yield from``. Bindings go on the trail; each clause undoes the previous
clause's bindings before it tries its head. The source is generated only from the
:class:`~posplan.compiler.program.Program`'s data: atoms and numbers appear as ``repr``
literals or as entries of a constant table, never as user text spliced into code.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from posplan.compiler.program import Clause, Literal
from posplan.compiler.terms import Str, Struct, Term, Var, slots_of
from posplan.engine.runtime import build as build_runtime

#: More first-argument keys than this and a predicate dispatches through a dict of
#: per-clause functions instead of an ``if`` chain.
INLINE_KEYS = 8

COMPARE_OPS = {"<": "<", "=<": "<=", ">": ">", ">=": ">=", "=:=": "==", "=\\=": "!="}
ORDER_OPS = {"==": "== 0", "\\==": "!= 0", "@<": "< 0", "@>": "> 0", "@=<": "<= 0", "@>=": ">= 0"}
INLINE_ARITH = {"+": "+", "-": "-", "*": "*"}
#: Literal kinds compiled as calls: goals, and in a goal typed by the user, `?G` of a
#: Horn predicate (the engine checks first that G is one).
CALLS = ("goal", "query")


@dataclass
class Emitter:
    """Collects the generated lines and the constants they refer to."""

    prefix: str = "K"
    lines: list[str] = field(default_factory=list)
    consts: dict[object, str] = field(default_factory=dict)
    values: dict[str, object] = field(default_factory=dict)
    counter: int = 0
    #: ``(first line, clause id)`` of each clause's code, 1-based lines: an error's
    #: traceback line tells which clause was running, at no cost while nothing fails.
    clause_lines: list[tuple[int, int]] = field(default_factory=list)

    def fresh(self, stem: str) -> str:
        self.counter += 1
        return f"{stem}{self.counter}"

    def const(self, value: object) -> str:
        """A Python expression for a constant. Atoms and numbers are written as their
        ``repr``; strings (``Str``) and large terms go into the constant table, the terms
        by identity (hashing a list nested 100000 deep would overflow the C stack).
        """
        if type(value) in (int, float, str):
            if type(value) is float and (value != value or value - value != 0 or value == 0):
                key: object = ("float", repr(value))  # inf, nan and -0.0 have no plain repr
            else:
                return repr(value)
        elif type(value) is Str:
            key = (Str, value)
        else:
            key = ("object", id(value))
        name = self.consts.get(key)
        if name is None:
            name = self.consts[key] = f"{self.prefix}{len(self.consts)}"
            self.values[name] = value
        return name

    def add(self, indent: int, text: str) -> None:
        self.lines.append("    " * indent + text)


def number(value: object) -> int:
    """``value`` if it is a non-negative integer (a slot, a clause id, an arity), else a
    ValueError: only such numbers, never text from the program, go into generated names.
    """
    if type(value) is not int or value < 0:
        raise ValueError(f"not a slot, id or arity: {value!r}")
    return value


def function_name(index: int) -> str:
    """The generated function of predicate number ``index``."""
    return f"p{number(index)}"


def function_number(name: str) -> int:
    """The predicate number of a name made by :func:`function_name`."""
    if not (name[:1] == "p" and name[1:].isdigit() and name[1:].isascii()):
        raise ValueError(f"not a generated function name: {name!r}")
    return int(name[1:])


class ClauseCompiler:
    """Generates the code of one clause inside its predicate's generator."""

    def __init__(self, em: Emitter, names: dict[str, str], clause: Clause, args: list[str]):
        self.em = em
        self.names = names
        self.clause = clause
        self.args = args
        self.seen: set[int] = set()
        # Head variables first met as a whole argument are that argument, not a copy.
        self.alias: dict[int, str] = {}

    def var(self, slot: int) -> str:
        return self.alias.get(slot) or f"v{number(slot)}"

    # --- head -----------------------------------------------------------------------

    def match(
        self, indent: int, expr: str, pat: Term, derefed: bool = False, known: bool = False
    ) -> None:
        """Lines that unify run-time term ``expr`` with head pattern ``pat``; failure is a
        ``break`` out of the clause's ``while True``. ``known``: the first-argument
        dispatch has already found ``expr`` bound, with ``pat``'s principal functor.
        """
        em = self.em
        if known and not isinstance(pat, Var):
            if isinstance(pat, Struct):
                for i, arg in enumerate(pat.args, 1):
                    self.match(indent, f"{expr}[{i}]", arg)
            return
        if isinstance(pat, Var):
            if pat.slot in self.seen:
                em.add(indent, f"if not unify({self.var(pat.slot)}, {expr}): break")
            else:
                self.seen.add(pat.slot)
                if expr.isidentifier():  # an argument: use it under its own name
                    self.alias[pat.slot] = expr
                else:
                    em.add(indent, f"v{number(pat.slot)} = {expr}")
            return
        x = expr if derefed else self.deref(indent, expr)
        if isinstance(pat, Struct) and _is_big(pat):  # see build_big
            em.add(indent, f"if not unify({x}, {self.build(pat)}): break")
            return
        if isinstance(pat, Struct):
            n = len(pat.args)
            em.add(indent, f"if type({x}) is Ref:")
            saved = set(self.seen)
            em.add(indent + 1, f"{x}.val = {self.build(pat)}; push({x})")
            self.seen = saved
            em.add(
                indent,
                f"elif type({x}) is tuple and len({x}) == {n + 1} and {x}[0] == {pat.name!r}:",
            )
            for i, arg in enumerate(pat.args, 1):
                self.match(indent + 1, f"{x}[{i}]", arg)
            em.add(indent, "else: break")
            # Both branches bind the same variables; the write branch's walruses count.
            self.seen |= slots_of(pat)
            return
        c = self.em.const(pat)
        em.add(indent, f"if type({x}) is Ref: {x}.val = {c}; push({x})")
        em.add(indent, f"elif not ({same_constant(x, pat, c)}): break")

    def deref(self, indent: int, expr: str) -> str:
        x = self.em.fresh("x")
        self.em.add(indent, f"{x} = {expr}")
        self.em.add(indent, f"while type({x}) is Ref and {x}.val is not None: {x} = {x}.val")
        return x

    # --- building terms -------------------------------------------------------------

    def build(self, t: Term) -> str:
        """A Python expression that builds run-time term ``t`` (first occurrences of
        variables become fresh Refs through ``:=``).
        """
        if isinstance(t, Var):
            if t.slot in self.seen:
                return self.var(t.slot)
            self.seen.add(t.slot)
            return f"(v{number(t.slot)} := Ref())"
        if isinstance(t, Struct):
            if _is_big(t):
                return self.build_big(t)
            parts = [repr(t.name)] + [self.build(a) for a in t.args]
            return "(" + ", ".join(parts) + ")"
        return self.em.const(t)

    def build_big(self, t: Struct) -> str:
        """A large term (a long list literal) is not spelt out as nested tuples, which
        Python's compiler cannot take: a ground one is a constant built once, any other is
        built at run time from the term itself as a template, its new variables read back.
        """
        slots = sorted(slots_of(t))
        if not slots:
            return self.em.const(build_runtime(t, []))
        template = self.em.const(t)
        frame = ", ".join(self.var(i) if i in self.seen else "None" for i in range(slots[-1] + 1))
        f, out = self.em.fresh("f"), self.em.fresh("t")
        new = [i for i in slots if i not in self.seen]
        self.seen.update(new)
        reads = "".join(f" (v{number(i)} := {f}[{i}])," for i in new)
        return f"(({out} := build({template}, ({f} := [{frame}]))),{reads})[0]"

    # --- body -----------------------------------------------------------------------

    def body(self, indent: int, literals: tuple[Literal, ...]) -> None:
        """Nested loops and conditions for the body; the innermost level yields."""
        em = self.em
        for pos, lit in enumerate(literals):
            last = pos == len(literals) - 1
            if lit.negated:
                self.negation(indent, lit)
                indent += 1
                continue
            term = lit.term
            if lit.kind in CALLS:
                call = self.call_expr(term)
                if last:
                    em.add(indent, f"yield from {call}")
                    return
                em.add(indent, f"for _ in {call}:")
                indent += 1
                continue
            cond = self.builtin(indent, term)
            if cond is False:
                em.add(indent, "pass  # fail: the clause has no solutions past here")
                return
            if cond is not True:
                em.add(indent, f"if {cond}:")
                indent += 1
        em.add(indent, "yield")

    def call_expr(self, term: Term) -> str:
        if isinstance(term, Struct):
            key = f"{term.name}/{len(term.args)}"
            args = [self.build(a) for a in term.args]
        else:
            key, args = f"{term}/0", []
        return f"{self.names[key]}({', '.join([*args, 'd + 1'])})"

    def negation(self, indent: int, lit: Literal) -> None:
        """Negation as failure: the goal is tried once, its bindings undone either way."""
        em = self.em
        flag, mark = em.fresh("ok"), em.fresh("m")
        em.add(indent, f"{mark} = len(TR)")
        if lit.kind in CALLS:
            # Variables first seen inside the negation stay local to it.
            saved = set(self.seen)
            em.add(indent, f"{flag} = True")
            em.add(indent, f"for _ in {self.call_expr(lit.term)}: {flag} = False; break")
            self.seen = saved
        else:
            saved = set(self.seen)
            cond = self.builtin(indent, lit.term)
            self.seen = saved
            em.add(indent, f"{flag} = not ({cond})")
        em.add(indent, f"while len(TR) > {mark}: TR.pop().val = None")
        em.add(indent, f"if {flag}:")

    def builtin(self, indent: int, term: Term) -> str | bool:
        """A condition expression for a built-in (True when it always succeeds, False
        when it always fails); lines it needs first are emitted at ``indent``.
        """
        if term == "true":
            return True
        if term in ("fail", "false"):
            return False
        assert isinstance(term, Struct) and len(term.args) == 2, term
        op, (a, b) = term.name, term.args
        if op == "=":
            if isinstance(a, Var) and a.slot not in self.seen and a.slot not in slots_of(b):
                self.em.add(indent, f"v{number(a.slot)} = {self.build(b)}")
                self.seen.add(a.slot)
                return True
            return f"unify({self.build(a)}, {self.build(b)})"
        if op == "\\=":
            m = self.em.fresh("m")
            r = self.em.fresh("r")
            self.em.add(indent, f"{m} = len(TR); {r} = not unify({self.build(a)}, {self.build(b)})")
            self.em.add(indent, f"while len(TR) > {m}: TR.pop().val = None")
            return r
        if op == "is":
            value = self.arith(b)
            if value.startswith("("):  # inline + - *: a float result may overflow
                value = f"chk{value}"
            if isinstance(a, Var) and a.slot not in self.seen:
                self.em.add(indent, f"v{number(a.slot)} = {value}")
                self.seen.add(a.slot)
                return True
            # The value first: a variable first met on the right (`C is C + 1`) must be
            # made before the left side reads it.
            tmp = self.em.fresh("n")
            self.em.add(indent, f"{tmp} = {value}")
            return f"unify({self.build(a)}, {tmp})"
        if op in COMPARE_OPS:
            return f"{self.arith(a)} {COMPARE_OPS[op]} {self.arith(b)}"
        if op in ORDER_OPS:
            return f"compare({self.build(a)}, {self.build(b)}) {ORDER_OPS[op]}"
        raise ValueError(f"no code for the built-in {op}/2")

    def arith(self, t: Term) -> str:
        """A Python expression evaluating arithmetic term ``t`` the way ``is/2`` does."""
        if isinstance(t, bool) or not isinstance(t, (int, float, Var, Struct)):
            return f"ev({self.build(t)})"
        if isinstance(t, (int, float)):
            return repr(t)
        if isinstance(t, Var):
            return f"ev({self.build(t)})"
        if len(t.args) == 2 and t.name in INLINE_ARITH:
            left, right = self.arith(t.args[0]), self.arith(t.args[1])
            return f"({left} {INLINE_ARITH[t.name]} {right})"
        return f"ev({self.build(t)})"


def _is_big(t: Term, limit: int = 40, deepest: int = 10) -> bool:
    """Whether ``t`` has more than ``limit`` nodes or nests deeper than ``deepest`` (each
    level of a head pattern is a level of indentation), counted iteratively.
    """
    stack, n = [(t, 0)], 0
    while stack:
        x, depth = stack.pop()
        n += 1
        if n > limit or depth > deepest:
            return True
        if isinstance(x, Struct):
            stack.extend((a, depth + 1) for a in x.args)
    return False


def same_constant(x: str, value: Term, c: str) -> str:
    """The condition that bound term ``x`` is the constant ``value`` (written ``c``):
    same type and value, and for 0.0 the same sign, as Prolog tells -0.0 from 0.0.
    """
    test = f"type({x}) is {type(value).__name__} and {x} == {c}"
    if type(value) is float and value == 0:
        test += f" and str({x}) == {str(value)!r}"
    return test
