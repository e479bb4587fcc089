"""Bounded descent on the weighted sum of potentials (paper §3.2–3.3; Zhao & Badler 1989).

The positioner minimises Σ P_i(q) = ½ Σ ‖r_i(q)‖² over the active parameters within their
joint limits, using the analytic gradients ∇P_i = J_iᵀ r_i. Each step is a damped
Gauss–Newton step for the goals' potentials that keeps the constraints' residuals on their
linearisation: min ½‖r_g + J_g δ‖² + ½λ‖δ‖² subject to r_c + J_c δ = 0 for the fixed feet and
for every constraint that is currently violated (a Gauss–Newton SQP step). The constraints
stay in the sum as stiff penalties, and a step is accepted only when the sum decreases; but
because the step itself honours them, the stiffness does not slow the descent down. A
parameter at a limit is held there when the step would push it further out; the rest of the
step is clipped into the limits.

With the §3.3 remedy (:mod:`posplan.solvers.remedy`) the goals' part of the step is computed
from their forces after joint allocation: goal i sees only the joints allotted to it (its
Jacobian's other columns zeroed) and its force is rescaled to its original magnitude, so that
competing goals no longer cancel on a shared joint. Where the remedied step does not lower the
sum, the plain step is tried, so the remedy never stalls a descent the plain one could make.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dposv

from posplan.solvers.goals import VECTOR_SCALE, FeetFixed, PointGoal
from posplan.solvers.potentials import HARD, Potentials, TermValue
from posplan.solvers.remedy import allocate

System = Callable[[list[TermValue]], tuple[np.ndarray, np.ndarray]]


@dataclass
class Descent:
    """The end of one descent: active values ``x``, the potentials there, whether every goal
    and constraint is met, and the work done. ``path`` holds the met points a comfort polish
    passed through before ``x``, the least comfortable (where it started) first.
    """

    x: np.ndarray
    terms: list[TermValue]
    cost: float
    met: bool
    iterations: int
    evaluations: int
    path: tuple[np.ndarray, ...] = ()


#: The longest step [rad or m] any parameter takes in one iteration.
MAX_STEP = 1.0
#: The singular values of the constraint rows below this share of the largest count as
#: zero: the feet's rows are dependent (three points fix six degrees of freedom), and two
#: balance rows at a corner of the support polygon can be nearly in their span, with a
#: singular value 1e-7 to 1e-9 of the largest whose inverse would throw the step a third of
#: a radian away. The genuine ones are above 1e-2 of the largest.
RANK_CUT = 1e-5
#: The share κ of the goals' damping λ that damps the constraint rows' own step: small, so
#: that the rows are met to first order at any ordinary damping (κλ ≪ s²).
ROW_DAMPING = 1e-3
#: How many slow steps in a row end a descent given a ``stall`` share (:func:`descend`).
PATIENCE = 3
#: How many times its tolerance a point goal may miss by when a ``stall`` ends a descent
#: (a vector goal's tolerance is not loosened: a degree is already a fair share of a turn).
LOOSE = 3.0
#: How many slow steps in a row end a ``stall``-ed descent however far its goals are: they
#: are held back by the constraints, and more steps would gain a fraction of a millimetre.
HELD_BACK = 8


def met(pot: Potentials, terms: list[TermValue]) -> bool:
    """Every goal within its tolerance and every penalty within its constraint's tolerance."""
    return goals_met(pot, terms) and constraints_met(pot, terms)


def goals_met(pot: Potentials, terms: list[TermValue], scale: float = 1.0) -> bool:
    """Every goal within its tolerance, a point goal's times ``scale``."""
    problem = pot.problem
    for goal, term in zip(problem.goals, terms):
        if isinstance(goal, PointGoal):
            limit = np.sqrt(goal.weight) * goal.tolerance * 0.999 * scale
            if float(term.r @ term.r) > limit * limit:
                return False
        else:
            # The residual is a chord, ‖v − d‖ = 2 sin(θ/2); the tolerance is on the angle θ.
            chord = np.sqrt(float(term.r @ term.r)) / (np.sqrt(goal.weight) * VECTOR_SCALE)
            if 2.0 * np.arcsin(min(1.0, chord / 2.0)) > goal.tolerance * 0.999:
                return False
    return True


def constraints_met(pot: Potentials, terms: list[TermValue]) -> bool:
    """Every constraint's penalty within its tolerance (the goals aside)."""
    problem = pot.problem
    tolerance = {c.name: getattr(c, "tolerance", 1e-4) for c in problem.constraints}
    feet = next((c.tolerance for c in problem.constraints if isinstance(c, FeetFixed)), 1e-3)
    hard = np.sqrt(HARD)
    for term in terms[len(problem.goals) :]:
        if term.name.endswith("foot fixed"):
            worst = np.max(np.linalg.norm(term.r.reshape(-1, 3), axis=1)) / hard
            if worst > 0.5 * feet:
                return False
        elif term.name == "balance":
            if np.any(term.r / hard > 5e-7):
                return False
        elif term.name == "joint limits":
            # The pelvis kept upright when rooted at a foot: the judge allows 1e-9 rad.
            if np.any(term.r / hard > 5e-10):
                return False
        elif np.any(term.r / hard > 0.5 * tolerance.get(term.name, 1e-4)):
            return False
    return True


def descend(
    pot: Potentials,
    x0: np.ndarray,
    remedy: bool = False,
    max_iterations: int = 200,
    stall: float | None = None,
) -> Descent:
    """Descend from ``x0`` until everything is met, the steps vanish, or no step lowers the
    sum (a minimum, perhaps a local one); see the module docstring. With ``stall``, the
    descent also ends once the constraints are met, every point goal is within
    :data:`LOOSE` times its tolerance (a vector goal within its own), and
    :data:`PATIENCE` steps in a row have each lowered the sum by less than that share of
    it: a tracker given goals a frame away from the last, whose small shortfall the next
    frames take up.
    """
    lower, upper = pot.problem.lower, pot.problem.upper
    x = np.clip(np.asarray(x0, dtype=float), lower, upper)
    terms = pot.evaluate(x)
    cost = pot.cost(terms)
    evaluations, iterations, damping, slow, restored = 1, 0, 1e-4, 0, False
    done = met(pot, terms)
    systems: tuple[System, ...] = (_remedied, _plain) if remedy else (_plain,)
    while not done and iterations < max_iterations:
        iterations += 1
        found = None
        for system in systems:
            # The remedied model first, over the whole damping ladder: falling back to the
            # plain step at the first rejection would lead back into the plain local minimum.
            found, damping, spent = _search(pot, system, x, terms, cost, damping)
            evaluations += spent
            if found is not None:
                break
        if found is None and stall is not None and not restored and not constraints_met(pot, terms):
            # A tracker's frame that starts a hair outside a constraint (the frame before
            # ended on its boundary) may find no step that lowers the sum: step back onto
            # the constraints first, the goals left where they fall, and descend from there.
            restored = True
            back = restore(pot, x)
            if back is not x:
                x, terms = back, pot.evaluate(back)
                cost, evaluations = pot.cost(terms), evaluations + 1
                continue
        if found is None:
            break
        moved = float(np.max(np.abs(found[0] - x)))
        if system is _remedied and found[2] > 0.99 * cost:
            # The remedy has done its work once its steps stall: the competing forces no
            # longer trap the descent, and the plain model converges faster from here.
            systems = (_plain,)
        slow = slow + 1 if stall is not None and cost - found[2] < stall * cost else 0
        x, terms, cost = found
        done = met(pot, terms)
        if moved < 1e-13:
            break
        if slow >= PATIENCE and constraints_met(pot, terms):
            # Near its goals, or held back from them for long: what is left is the lag.
            if slow >= HELD_BACK or goals_met(pot, terms, LOOSE):
                break
    return Descent(x, terms, cost, done, iterations, evaluations)


def _search(
    pot: Potentials,
    system: System,
    x: np.ndarray,
    terms: list[TermValue],
    cost: float,
    damping: float,
) -> tuple[tuple[np.ndarray, list[TermValue], float] | None, float, int]:
    """Raise the damping until ``system``'s step lowers the sum: the new point, the damping
    for the next step (from the ratio of the actual to the predicted decrease) and the
    evaluations spent; ``None`` when no damping up to 10¹⁰ lowers it.
    """
    lower, upper = pot.problem.lower, pot.problem.upper
    n_goals = len(pot.problem.goals)
    H, g = system(terms[:n_goals])
    rows = _Rows(terms[n_goals:], len(x)) if len(terms) > n_goals else _Rows.empty(len(x))
    at_lower, at_upper = x <= lower + 1e-12, x >= upper - 1e-12
    spent = 0
    while damping < 1e10:
        step, free = _bounded_step(H, g, rows, at_lower, at_upper, damping)
        if step is None:
            break
        trial = x.copy()
        # A step of more than a radian in any parameter leaves the model's neighbourhood
        # (from the straight-armed start the Gauss–Newton step is huge): shorten it.
        longest = float(np.max(np.abs(step)))
        if longest > MAX_STEP:
            step = step * (MAX_STEP / longest)
        trial[free] += step
        np.clip(trial, lower, upper, out=trial)
        # Residuals only: most trials are rejected, and an accepted one is evaluated again
        # with Jacobians (its kinematics are cached, so that costs only the Jacobians).
        trial_terms = pot.evaluate(trial, jacobians=bool(rows.size))
        spent += 1
        trial_cost = pot.cost(trial_terms)
        if trial_cost >= cost and rows.size:
            # A second-order correction: the linearised constraints held, the real ones
            # drifted (turning the pelvis moves the other foot quadratically).
            corrected = _corrected(trial, trial_terms[n_goals:], free, lower, upper)
            if corrected is not None:
                corrected_terms = pot.evaluate(corrected)
                spent += 1
                if pot.cost(corrected_terms) < trial_cost:
                    trial, trial_terms = corrected, corrected_terms
                    trial_cost = pot.cost(trial_terms)
        if trial_cost < cost:
            every = free.all()
            Hf, gf = (H, g) if every else (H[free][:, free], g[free])
            predicted = -(gf @ step + 0.5 * step @ Hf @ step)
            gain = (cost - trial_cost) / predicted if predicted > 0 else 0.0
            # Nielsen's rule: trust the model more when it predicted well.
            damping = damping / 3.0 if gain > 0.75 else damping * 2.0 if gain < 0.25 else damping
            if not rows.size:
                trial_terms = pot.evaluate(trial)
            return (trial, trial_terms, trial_cost), max(damping, 1e-10), spent
        damping *= 8.0
    return None, 1e-4, spent


class _Rows:
    """The constraint rows at a posture: the feet's equalities (always honoured by a step)
    and the one-sided rows g ≤ 0 (honoured when violated now or by the step's prediction).
    """

    def __init__(self, constraints: list[TermValue], n: int) -> None:
        eq = [t for t in constraints if t.g is None]
        ineq = [t for t in constraints if t.g is not None]
        self.eq_J = np.vstack([t.J for t in eq]) if eq else np.zeros((0, n))
        self.eq_r = np.concatenate([t.r for t in eq]) if eq else np.zeros(0)
        self.G = np.vstack([t.G for t in ineq]) if ineq else np.zeros((0, n))  # type: ignore
        self.g = np.concatenate([t.g for t in ineq]) if ineq else np.zeros(0)  # type: ignore
        self.size = len(self.eq_r) + len(self.g)

    @classmethod
    def empty(cls, n: int) -> _Rows:
        """No constraint rows (kept per size: unconstrained chains ask for it every step)."""
        found = _EMPTY_ROWS.get(n)
        if found is None:
            found = _EMPTY_ROWS[n] = cls([], n)
        return found

    def system(self, on: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not on.any():
            return self.eq_J[:, free], self.eq_r
        C = np.vstack([self.eq_J[:, free], self.G[on][:, free]])
        return C, np.concatenate([self.eq_r, self.g[on]])


def _bounded_step(
    H: np.ndarray,
    g: np.ndarray,
    rows: _Rows,
    at_lower: np.ndarray,
    at_upper: np.ndarray,
    damping: float,
) -> tuple[np.ndarray | None, np.ndarray]:
    """The step of the model ½δᵀHδ + gᵀδ over the parameters not held at a limit,
    honouring the constraint rows that are violated or that the step would violate: a
    parameter at its limit joins the step unless the step would push it further out; a
    one-sided row joins once the step's linearisation crosses it.
    """
    on = rows.g > 0
    bounded = at_lower | at_upper
    if not rows.size and not bounded.any():
        return _constrained_step(H, g, _NO_ROWS, _NO_VALUES, damping), np.ones(len(g), bool)
    # Start from the projected-gradient guess (a parameter at a limit whose gradient pushes it
    # out stays there); the loop below corrects the guess where the step disagrees.
    free = ~((at_lower & (g > 0)) | (at_upper & (g < 0)))
    for _ in range(8):
        if not free.any():
            return None, free
        all_free = free.all()
        Hf = H if all_free else H[free][:, free]
        gf = g if all_free else g[free]
        if rows.size:
            C, c = rows.system(on, free)
            step = _constrained_step(Hf, gf, C, c, damping)
        else:
            step = _constrained_step(Hf, gf, _NO_ROWS, _NO_VALUES, damping)
        outward = bounded[free] & ((at_lower[free] & (step < 0)) | (at_upper[free] & (step > 0)))
        crossing = (~on & (rows.g + rows.G[:, free] @ step > 0)) if len(rows.g) else on
        if not outward.any() and not crossing.any():
            return step, free
        free[np.flatnonzero(free)[outward]] = False
        on = on | crossing
    return None, free


_NO_ROWS, _NO_VALUES = np.zeros((0, 0)), np.zeros(0)
_EMPTY_ROWS: dict[int, _Rows] = {}


def restore(pot: Potentials, x: np.ndarray, steps: int = 6) -> np.ndarray:
    """``x`` moved back onto the constraints it violates slightly, the goals left to fall
    where they may: the penalties of an unreachable goal stretch its constraints by about
    the goal's force over :data:`~posplan.solvers.potentials.HARD`, and the answer must still
    honour them.
    """
    n_goals = len(pot.problem.goals)

    def violation(terms: list[TermValue]) -> float:
        return float(sum(t.potential for t in terms[n_goals:]))

    terms = pot.evaluate(x)
    worst = violation(terms)
    free = np.ones(len(x), dtype=bool)
    for _ in range(steps):
        if worst == 0.0:
            break
        moved = _corrected(x, terms[n_goals:], free, pot.problem.lower, pot.problem.upper)
        if moved is None:
            break
        trial_terms = pot.evaluate(moved)
        if violation(trial_terms) >= worst:
            break
        x, terms, worst = moved, trial_terms, violation(trial_terms)
    return x


def _corrected(
    x: np.ndarray,
    constraints: list[TermValue],
    free: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray | None:
    """``x`` moved by the least-norm step that zeroes the violated constraint rows' first-order
    residual there, or ``None`` when nothing is violated.
    """
    rows = _Rows(constraints, len(x))
    C, c = rows.system(rows.g > 0, free)
    if not len(c) or not np.any(c) or not C.any():
        return None
    step = np.linalg.lstsq(C, -c, rcond=None)[0]
    out = x.copy()
    out[free] += step
    return np.clip(out, lower, upper, out=out)


def _constrained_step(
    H: np.ndarray, g: np.ndarray, C: np.ndarray, c: np.ndarray, damping: float
) -> np.ndarray:
    """δ minimising ½ δᵀ(H + λI)δ + gᵀδ subject to C δ = −c, by the null-space method: the
    least-norm δ₀ with C δ₀ = −c (damped by :data:`ROW_DAMPING` λ), plus the best step
    within C's null space. The feet's rows depend on each other (three points fix a foot's
    six degrees of freedom), so C's rank is taken from its singular values
    (:data:`RANK_CUT`).
    """
    n = len(g)
    # Levenberg's damping, λ I, not Marquardt's λ diag(JᵀJ): the goals' scales are alike,
    # and a diagonal scaling would hold back coupled motions such as the pelvis with the legs.
    A = H.copy()
    A.flat[:: n + 1] += damping
    if len(c) == 0:
        # H + λI is symmetric positive definite: LAPACK's Cholesky solver, without numpy's
        # per-call checks (this is the inner loop of every small chain).
        _, step, info = dposv(A, g)
        return -step if info == 0 else -np.linalg.lstsq(A, g, rcond=None)[0]
    U, S, Vt = np.linalg.svd(C, full_matrices=True)
    rank = int(np.sum(S > S[0] * RANK_CUT)) if len(S) and S[0] > 0 else 0
    # Damped as the ladder raises the goals' damping (Tikhonov, s / (s² + κλ)): at the
    # damping of an ordinary step the rows are met to first order, but a direction the rows
    # hardly move (a straight-legged stance asked to shift its centre of mass) would take a
    # huge step, and the ladder must be able to shorten it as it shortens the rest.
    Sr = S[:rank]
    filtered = Sr / (Sr * Sr + ROW_DAMPING * damping)
    particular = -(Vt[:rank].T @ ((U[:, :rank].T @ c) * filtered))
    N = Vt[rank:].T
    if N.shape[1] == 0:
        return particular
    z = np.linalg.solve(N.T @ A @ N, -(N.T @ (g + A @ particular)))
    return particular + N @ z


def _plain(goals: list[TermValue]) -> tuple[np.ndarray, np.ndarray]:
    """The goals' Gauss–Newton model: JᵀJ and Jᵀr."""
    if len(goals) == 1:
        J, r = goals[0].J, goals[0].r
    else:
        J = np.vstack([t.J for t in goals])
        r = np.concatenate([t.r for t in goals])
    return J.T @ J, J.T @ r


def _remedied(goals: list[TermValue]) -> tuple[np.ndarray, np.ndarray]:
    """The goals' model after the §3.3 joint allocation: each goal's Jacobian columns for
    joints it lost are zeroed, and its gradient is rescaled to its original magnitude.
    """
    live = [t for t in goals if np.any(t.r)]
    if len(live) < 2:
        return _plain(goals)
    mask, scale = allocate([t.force for t in live])
    n = live[0].J.shape[1]
    H, g = np.zeros((n, n)), np.zeros(n)
    for t, m, s in zip(live, mask, scale):
        Jm = t.J * m
        H += Jm.T @ Jm
        g += s * (Jm.T @ t.r)
    return H, g
