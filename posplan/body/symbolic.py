"""The figure's forward kinematics as CasADi expressions, for the NLP positioner (paper §3.2).

:class:`SymbolicKinematics` runs the same :func:`~posplan.body.kinematics.walk` that the
numeric :class:`~posplan.body.kinematics.Pose` runs, with :class:`CasadiOps` in place of numpy
and a symbolic posture ``q`` (an ``SX`` vector over :attr:`Body.params`, joint angles
``θ = B q``), so that the two kinematics share one definition. It covers the body proper (the
finger joints are left out: no control point lies on them). It is built once per
:class:`~posplan.body.model.Body` (:func:`symbolic_kinematics`) and compiles
:class:`casadi.Function` objects on request, cached by what they compute.

A positioner that varies only some parameters has two ways in:

- call a compiled function on an assembled posture, ``f(sk.assemble(active, x, p))``, where
  ``x`` is its decision vector and ``p`` the full posture (numeric, or a symbolic parameter
  so that one NLP serves every seed). Nothing is rebuilt per problem; CasADi differentiates
  through the call.
- :meth:`SymbolicKinematics.restricted` substitutes the fixed values into the expressions,
  which folds their trigonometry into constants: smaller graphs, rebuilt per problem.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from posplan.body.anthropometry import BodyError
from posplan.body.kinematics import walk

if TYPE_CHECKING:
    from posplan.body.model import Body

#: What :meth:`SymbolicKinematics.function` can compute.
KINDS = ("points", "vectors", "com")


def _const(v: Any) -> Any:
    """A numpy vector or matrix as a CasADi constant whose zero entries are structural, so
    that products with it skip them.
    """
    if isinstance(v, np.ndarray):
        return ca.sparsify(ca.DM(np.array(v, dtype=float)))
    return v


class CasadiOps:
    """Symbolic arithmetic for :func:`~posplan.body.kinematics.walk` (CasADi ``SX``)."""

    def identity(self) -> ca.SX:
        return ca.SX.eye(3)

    def zero(self) -> ca.SX:
        return ca.SX(3, 1)

    def rotation(self, axis: np.ndarray, angle: Any) -> ca.SX:
        # Rodrigues' formula regrouped for a constant unit axis a:
        # R = a aᵀ + cos θ (I − a aᵀ) + sin θ [a]ₓ, built entry by entry so that the zeros
        # of an axis-aligned rotation stay structural (most of the skeleton's axes are).
        a = np.asarray(axis, dtype=float)
        outer = np.outer(a, a)
        cross = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        c, s = ca.cos(angle), ca.sin(angle)
        r = ca.SX(3, 3)
        for i in range(3):
            for k in range(3):
                const, cos_w, sin_w = outer[i, k], (i == k) - outer[i, k], cross[i, k]
                if const == 0.0 and cos_w == 0.0 and sin_w == 0.0:
                    continue
                r[i, k] = const + cos_w * c + sin_w * s
        return r

    def principal_rotation(self, column: int, sign: float, angle: Any) -> ca.SX:
        axis = np.zeros(3)
        axis[column] = sign
        return self.rotation(axis, angle)

    def compose(self, a: ca.SX, b: ca.SX) -> ca.SX:
        return ca.mtimes(a, b)

    def apply(self, r: ca.SX, v: Any) -> ca.SX:
        return ca.mtimes(r, _const(v))

    def add(self, a: Any, b: Any) -> ca.SX:
        return _const(a) + _const(b)

    def scale(self, v: Any, s: Any) -> ca.SX:
        return _const(v) * s


CASADI = CasadiOps()


class SymbolicKinematics:
    """The body's control points, control vectors and centre of mass as ``SX`` expressions
    of the posture :attr:`q` [m, rad], and compiled functions of them.

    Build it through :func:`symbolic_kinematics`, which keeps one per body.
    """

    def __init__(self, body: Body) -> None:
        self.body = body
        #: The posture, an ``SX`` column over :attr:`Body.params`.
        self.q = ca.SX.sym("q", len(body.params))
        theta = ca.mtimes(_const(np.asarray(body.coupling)), self.q)
        frames, _ = walk(
            body, [theta[d] for d in range(len(body.dofs))], CASADI, range(body.body_joints)
        )
        self._rotations = {j: r for j, (r, _) in frames.items()}
        self._positions = {j: p for j, (_, p) in frames.items()}
        self._points: dict[str, ca.SX] = {}
        self._vectors: dict[str, ca.SX] = {}
        self._com: ca.SX | None = None
        self._functions: dict[tuple[Any, ...], ca.Function] = {}

    # -- expressions ----------------------------------------------------------------------

    def _local_point(self, joint: int, offset: Sequence[float]) -> ca.SX:
        if joint not in self._positions:
            raise BodyError(
                f"joint {self.body.joints[joint].name!r} is a finger joint, "
                "which the symbolic kinematics leaves out"
            )
        return self._positions[joint] + ca.mtimes(
            self._rotations[joint], _const(np.asarray(offset, dtype=float))
        )

    def point_expr(self, name: str) -> ca.SX:
        """A control point's world position (``SX`` 3-vector) [m]; ``com`` is the centre of
        mass, as in :meth:`Pose.point`.
        """
        if name == "com":
            return self.com_expr()
        if name not in self._points:
            cp = self.body.point(name)
            self._points[name] = self._local_point(cp.joint, cp.offset)
        return self._points[name]

    def vector_expr(self, name: str) -> ca.SX:
        """A control vector's world direction (``SX`` unit 3-vector); a vector between two
        control points is normalised, as in :meth:`Pose.vector`.
        """
        if name not in self._vectors:
            cv = self.body.vector(name)
            if cv.between is not None:
                d = self.point_expr(cv.between[1]) - self.point_expr(cv.between[0])
                self._vectors[name] = d / ca.norm_2(d)
            else:
                self._vectors[name] = ca.mtimes(
                    self._rotations[cv.joint], _const(np.asarray(cv.direction, dtype=float))
                )
        return self._vectors[name]

    def com_expr(self) -> ca.SX:
        """The whole-body centre of mass, Σ mᵢ cᵢ / M (``SX`` 3-vector) [m]."""
        if self._com is None:
            total = ca.SX(3, 1)
            for s in self.body.segments:
                total += s.mass * self._local_point(s.joint, s.com)
            self._com = total / self.body.total_mass
        return self._com

    def expr(self, kind: str, names: Sequence[str] = ()) -> ca.SX:
        """The ``points`` or ``vectors`` named, or the ``com``, as a 3 × k ``SX`` matrix
        (one column per name, in order; k = 1 for the centre of mass).
        """
        if kind == "points":
            return ca.horzcat(*[self.point_expr(n) for n in names])
        if kind == "vectors":
            return ca.horzcat(*[self.vector_expr(n) for n in names])
        if kind == "com":
            return self.com_expr()
        raise BodyError(f"kind: expected one of {', '.join(KINDS)}, got {kind!r}")

    # -- compiled functions ---------------------------------------------------------------

    def function(self, kind: str, names: Sequence[str] = ()) -> ca.Function:
        """``f(q) -> 3 × k`` matrix of :meth:`expr` (``kind`` ``points``, ``vectors`` or
        ``com``), compiled once per ``(kind, names)``.
        """
        key = ("value", kind, tuple(names))
        if key not in self._functions:
            self._functions[key] = ca.Function(
                kind, [self.q], [self.expr(kind, names)], ["q"], ["value"]
            )
        return self._functions[key]

    def jacobian_function(
        self, kind: str, names: Sequence[str] = (), active: Sequence[int] | None = None
    ) -> ca.Function:
        """``f(q) -> (value 3 × k, jacobian 3k × m)``: rows ``3i .. 3i+2`` are the derivative
        of column ``i`` of the value with respect to the parameters ``active`` (all of them
        when ``None``, m = len(body.params)) [m/rad or 1/rad]. Compiled once per
        ``(kind, names, active)``.
        """
        cols = tuple(range(len(self.body.params)) if active is None else _checked(self, active))
        key = ("jacobian", kind, tuple(names), cols)
        if key not in self._functions:
            value = self.expr(kind, names)
            jac = ca.jacobian(ca.vec(value), self.q[list(cols)])
            self._functions[key] = ca.Function(
                f"{kind}_jacobian", [self.q], [value, jac], ["q"], ["value", "jacobian"]
            )
        return self._functions[key]

    def points_function(self, names: Sequence[str]) -> ca.Function:
        return self.function("points", names)

    def vectors_function(self, names: Sequence[str]) -> ca.Function:
        return self.function("vectors", names)

    def com_function(self) -> ca.Function:
        return self.function("com")

    # -- a subset of the parameters -------------------------------------------------------

    def assemble(self, active: Sequence[int], x: Any, rest: Any) -> Any:
        """The full posture with ``x`` (len(active)) at the indices ``active`` and ``rest``
        (a full posture, numeric or symbolic) elsewhere: ``q = E x + (I − E Eᵀ) rest`` with
        the constant selection matrix E, so it costs two products in any CasADi type.
        """
        cols = _checked(self, active)
        n, m = len(self.body.params), len(cols)
        select = ca.DM(ca.Sparsity.triplet(n, m, list(cols), list(range(m))), 1.0)
        kept = sorted(set(range(n)) - set(cols))
        keep_m = ca.DM(ca.Sparsity.triplet(n, n, kept, kept), 1.0)
        return ca.densify(ca.mtimes(select, _const(x)) + ca.mtimes(keep_m, _const(rest)))

    def restricted(
        self, active: Sequence[int], q_fixed: np.ndarray
    ) -> tuple[ca.SX, Callable[[ca.SX], ca.SX]]:
        """A symbol ``x`` for the parameters ``active`` and a function that rewrites an
        expression of :attr:`q` into one of ``x``, with every other parameter held at its
        value in ``q_fixed`` [m, rad] (folded into constants).
        """
        q_fixed = np.asarray(q_fixed, dtype=float)
        if q_fixed.shape != (len(self.body.params),):
            raise BodyError(
                f"q_fixed: expected {len(self.body.params)} values, got shape {q_fixed.shape}"
            )
        x = ca.SX.sym("x", len(_checked(self, active)))
        q = self.assemble(active, x, q_fixed)

        def substitute(e: ca.SX) -> ca.SX:
            return ca.substitute(e, self.q, q)

        return x, substitute


def _checked(sk: SymbolicKinematics, active: Sequence[int]) -> list[int]:
    n = len(sk.body.params)
    cols = [int(k) for k in active]
    bad = [k for k in cols if not 0 <= k < n]
    if bad:
        raise BodyError(f"active: parameter index {bad[0]} is outside 0..{n - 1}")
    if len(set(cols)) != len(cols):
        raise BodyError("active: a parameter index appears twice")
    return cols


def symbolic_kinematics(body: Body) -> SymbolicKinematics:
    """The body's :class:`SymbolicKinematics`, built on first use and kept with the body."""
    cached = body.__dict__.get("_symbolic")
    if cached is None:
        cached = SymbolicKinematics(body)
        body.__dict__["_symbolic"] = cached
    return cached
