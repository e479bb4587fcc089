"""A scene's signed-distance callback as a CasADi function, for clearance constraints
(paper §3.2: the positioner keeps the body clear of the scene's geometry).

A :class:`~posplan.solvers.goals.Clearance` gives its geometry as a Python callback, world
points (n, 3) → distances (n,) [m] and gradients (n, 3). :class:`DistanceCallback` lets a
compiled NLP call it on CasADi expressions: its input is the 3 × n matrix of the points (one
column per point), its output the n distances, and its Jacobian (n × 3n, block-diagonal, one
gradient per row) comes from the same call. The callback a compiled solver holds is reused
across problems of the same shape; :meth:`DistanceCallback.use` sets the field for one solve.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from posplan.world.regions import DistanceField


class DistanceCallback(ca.Callback):
    """d(x₁ … xₙ) [m] of the current field, for a 3 × n input of points [m]."""

    def __init__(self, name: str, n: int) -> None:
        ca.Callback.__init__(self)
        self.n = n
        self.field: DistanceField | None = None
        self.error: Exception | None = None
        self._jacobian: _DistanceJacobian | None = None
        self.construct(name, {})

    def use(self, field: DistanceField) -> None:
        self.field = field
        self.error = None

    def evaluate(self, points: ca.DM) -> tuple[np.ndarray, np.ndarray]:
        """Distances (n,) and gradients (n, 3) at the columns of ``points``. When the field
        raises, its error is kept for the caller and the answer is NaN, which makes IPOPT
        stop quietly (an exception would print CasADi's traceback on the terminal).
        """
        assert self.field is not None
        if self.error is None:
            try:
                d, grad = self.field(np.asarray(points, dtype=float).T.copy())
                return (
                    np.asarray(d, dtype=float).reshape(self.n),
                    np.asarray(grad, dtype=float).reshape(self.n, 3),
                )
            except Exception as exc:  # user code: the boundary reports it with its name
                self.error = exc
        return np.full(self.n, np.nan), np.full((self.n, 3), np.nan)

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(3, self.n)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n, 1)

    def eval(self, arg: list[ca.DM]) -> list[ca.DM]:
        return [ca.DM(self.evaluate(arg[0])[0])]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(
        self, name: str, inames: list[str], onames: list[str], opts: dict
    ) -> ca.Function:
        # CasADi keeps only a reference: the Python object must outlive the solver.
        self._jacobian = _DistanceJacobian(self, name, opts)
        return self._jacobian


class _DistanceJacobian(ca.Callback):
    """∂d/∂vec(points): row i holds point i's gradient in columns 3i … 3i + 2."""

    def __init__(self, parent: DistanceCallback, name: str, opts: dict) -> None:
        ca.Callback.__init__(self)
        self.parent = parent
        n = parent.n
        rows = [i for i in range(n) for _ in range(3)]
        self.pattern = ca.Sparsity.triplet(n, 3 * n, rows, list(range(3 * n)))
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 2  # the points and the (unused) nominal output

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = self.parent.n
        return ca.Sparsity.dense(3, n) if i == 0 else ca.Sparsity(n, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return self.pattern

    def eval(self, arg: list[ca.DM]) -> list[ca.DM]:
        _, grad = self.parent.evaluate(arg[0])
        # The pattern's nonzeros run column by column: point i's x, y, z in turn.
        return [ca.DM(self.pattern, grad.ravel())]
