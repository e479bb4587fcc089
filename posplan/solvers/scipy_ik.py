"""``scipy-ik``: the paper's potential-function positioner (paper §3.2–3.3; Zhao & Badler 1989).

"It treats task space conditions as objective functions or potential energy functions of
joint angles and finds joint angles that minimize a global objective function, a weighted sum
of individual objective functions." The backend:

1. descends on the weighted sum from the seed (:func:`~posplan.solvers.descent.descend`),
   with the §3.3 remedy when ``remedy`` is on;
2. if that stops short, restarts from up to ``restarts`` postures drawn, with a fixed random
   seed, ever further from the seed within the limits: a single-start local method fails on
   the reachable targets its joint limits trap it away from;
3. if still short, polishes the best point with SciPy's L-BFGS-B on the same sum (its
   analytic gradient Σ J_iᵀ r_i, the joint limits as bounds), and moves it back onto any
   constraint the unmet goals stretched;
4. once everything is met, and when the problem has a comfort objective, lowers the comfort
   cost in the null space of the goals and constraints
   (:func:`~posplan.solvers.comfort_polish.polish_comfort`): a lower priority than all of them.

(Polishing a trapped descent where it stopped rescues nothing, the joint limits hold it
there as they held the descent; it only refines the best answer to an unreachable goal.)

It returns the best posture found, judged by :func:`~posplan.solvers.placement.judge`.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

from posplan.solvers.backend import Positioner
from posplan.solvers.comfort_polish import polish_comfort
from posplan.solvers.descent import Descent, descend, met, restore
from posplan.solvers.placement import Placement, judge
from posplan.solvers.potentials import Potentials
from posplan.solvers.problem import PlacementProblem
from posplan.solvers.registry import register


class ScipyIK(Positioner):
    """Weighted-sum potential minimisation under joint limits, with the §3.3 remedy.

    ``remedy`` switches the §3.3 joint allocation on or off; ``restarts`` bounds the random
    restarts; ``polish`` enables the L-BFGS-B stage; ``seed`` fixes the restarts' random
    postures; ``max_iterations`` bounds each descent; ``comfort_iterations`` bounds the
    comfort polish (0 turns it off); ``stall`` ends a descent whose steps have stalled
    once its constraints hold (:func:`~posplan.solvers.descent.descend`; None: never).
    """

    key = "scipy-ik"
    description = "potential functions minimised under joint limits (Zhao & Badler), §3.3 remedy"

    def __init__(
        self,
        remedy: bool = True,
        restarts: int = 10,
        polish: bool = True,
        seed: int = 0,
        max_iterations: int = 200,
        rooted: bool = True,
        comfort_iterations: int = 12,
        stall: float | None = None,
    ) -> None:
        self.remedy = remedy
        self.stall = stall
        self.restarts = restarts
        self.polish = polish
        self.seed = seed
        self.max_iterations = max_iterations
        self.rooted = rooted
        self.comfort_iterations = comfort_iterations

    def solve(self, problem: PlacementProblem) -> Placement:
        start = time.perf_counter()
        pot = Potentials(problem, rooted=self.rooted)
        active = list(problem.active)
        x0 = problem.seed[active]
        best = descend(pot, x0, self.remedy, self.max_iterations, self.stall)
        iterations, evaluations, restarts = best.iterations, best.evaluations, 0
        rng = None
        while not best.met and restarts < self.restarts:
            restarts += 1
            rng = rng or np.random.default_rng(self.seed)
            spread = min(1.0, 0.25 * restarts)
            start_x = _scattered(problem, x0, rng, spread)
            trial = descend(pot, start_x, self.remedy, self.max_iterations, self.stall)
            iterations += trial.iterations
            evaluations += trial.evaluations
            if (not trial.met, trial.cost) < (not best.met, best.cost):
                best = trial
        if not best.met and self.polish:
            polished = _polish(pot, best.x)
            iterations += polished.iterations
            evaluations += polished.evaluations
            best = min(best, polished, key=lambda d: (not d.met, d.cost))
        if not best.met:
            restored = restore(pot, best.x)
            terms = pot.evaluate(restored)
            best = Descent(restored, terms, pot.cost(terms), met(pot, terms), 0, 0)
        elif problem.comfort is not None:
            polished_comfort = polish_comfort(pot, best, self.comfort_iterations)
            iterations += polished_comfort.iterations - best.iterations
            evaluations += polished_comfort.evaluations - best.evaluations
            best = polished_comfort
        placement = judge(
            problem,
            pot.posture(best.x),
            self.key,
            pot.pose_at(best.x),
            iterations=iterations,
            evaluations=evaluations,
            seconds=time.perf_counter() - start,
            restarts=restarts,
        )
        if not best.path:
            return placement
        return replace(placement, alternatives=tuple(pot.posture(x) for x in best.path))


def _scattered(
    problem: PlacementProblem, x0: np.ndarray, rng: np.random.Generator, spread: float
) -> np.ndarray:
    """A restart posture: each bounded parameter moved ``spread`` of the way from the seed
    to a uniform draw within its limits; the pelvis's translation stays where it is.
    """
    lo, hi = problem.lower, problem.upper
    bounded = (hi - lo) < 100.0
    draw = rng.uniform(np.where(bounded, lo, 0.0), np.where(bounded, hi, 0.0))
    return np.where(bounded, x0 + spread * (draw - x0), x0)


def _polish(pot: Potentials, x: np.ndarray) -> Descent:
    evaluations = 0

    def fun(v: np.ndarray) -> tuple[float, np.ndarray]:
        nonlocal evaluations
        evaluations += 1
        terms = pot.evaluate(v)
        r = np.concatenate([t.r for t in terms])
        J = np.vstack([t.J for t in terms])
        return 0.5 * float(r @ r), J.T @ r

    bounds = list(zip(pot.problem.lower, pot.problem.upper))
    result = minimize(
        fun,
        x,
        jac=True,
        method="L-BFGS-B",
        bounds=bounds,
        options={"maxiter": 500, "ftol": 1e-16, "gtol": 1e-12},
    )
    terms = pot.evaluate(result.x)
    return Descent(
        result.x, terms, pot.cost(terms), met(pot, terms), int(result.nit), evaluations + 1
    )


register(ScipyIK, builtin=True)
