"""One frame's posture: every active goal with the standing constraints, warm-started from the
frame before (paper §3.1, execution; §3.2-3.3, the body positioner).

Each frame the positioner is given the goals of the motions running then and the constraints
that always hold while the figure moves: the feet that are not stepping stay where they are,
the centre of mass stays over the support polygon of those feet (the polygon may be given, as
while the weight shifts onto the stance foot), the joints stay within their limits, and every
capsule keeps clear of the scene (the grasp's contact excepted). The solve starts from the
previous frame's posture and takes few iterations: the goals move little from frame to frame,
so the joint trajectories come out as smooth as the goals' paths.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from posplan.body import Body
from posplan.solvers.goals import (
    Balance,
    BodyClearance,
    CapsuleField,
    FeetFixed,
    Goal,
    JointLimits,
)
from posplan.solvers.placement import Placement
from posplan.solvers.problem import ProblemError, placement_problem
from posplan.solvers.scipy_ik import ScipyIK

#: The centre of mass's least margin [m] inside the support polygon while moving.
MOVING_MARGIN = 0.005
#: How far [m] short of :data:`MOVING_MARGIN` a frame's centre of mass may still stand.
BALANCE_SLACK = 0.002
#: The least clearance [m] each capsule keeps from the scene in a frame.
FRAME_CLEARANCE = 0.005
#: The names of the standing constraints (:meth:`FrameSolver.constraints`).
STANDING = ("feet fixed", "balance", "joint limits", "clearance")
#: Descent iterations per frame (warm-started, the goals a frame's motion away).
FRAME_ITERATIONS = 60
#: A frame's descent ends once the standing constraints hold and its steps lower the sum by
#: less than this share each: what is left of the goals is a frame's lag, taken up by the
#: next frames (the monitor judges the lag), not worth more iterations now.
FRAME_STALL = 0.05


@dataclass(frozen=True)
class Stance:
    """The feet that stand (``sides``: ``left``, ``right`` or both) and, when given, the
    support polygon the centre of mass is kept over (corners (x, y) [m]).
    """

    sides: tuple[str, ...] = ("left", "right")
    polygon: tuple[tuple[float, float], ...] | None = None

    @property
    def name(self) -> str:
        return "both" if len(self.sides) == 2 else self.sides[0]


@dataclass(frozen=True)
class FrameSolution:
    """A frame's posture ``q``, the positioner's placement (its residuals, what it could not
    meet; None when no goal ran), the time it took [s], and ``failure``: why the problem
    could not be posed, when it could not.
    """

    q: np.ndarray
    placement: Placement | None
    seconds: float
    failure: str | None = None
    feet: dict | None = None

    @property
    def ok(self) -> bool:
        return self.failure is None and (self.placement is None or self.placement.ok)

    @property
    def standing(self) -> bool:
        """Whether the standing constraints hold (the feet, the balance, the joint limits,
        the clearance): a frame that misses a goal but keeps them is still a posture.
        """
        if self.failure is not None:
            return False
        if self.placement is None:
            return True
        failed = set(self.placement.failed) & set(STANDING)
        # The margin is the solve's safety, not the support's edge: a centre of mass a
        # fraction of a millimetre short of it still stands (and holding the frame still
        # instead would leave it farther behind a support that moves on).
        kept = self.placement.residuals.get("balance", -1.0)
        if "balance" in failed and kept >= MOVING_MARGIN - BALANCE_SLACK:
            failed.discard("balance")
        return not failed

    @property
    def message(self) -> str:
        """What was not met, in words ("" when everything was)."""
        if self.failure is not None:
            return self.failure
        return "" if self.placement is None or self.placement.ok else self.placement.message


class FrameSolver:
    """The per-frame positioner of a figure ``body`` in a scene whose distance to capsules
    ``field`` gives (None: an empty scene; build one per grasp contact with
    :func:`~posplan.solvers.body_clearance.scene_capsule_field`).
    """

    def __init__(
        self, body: Body, iterations: int = FRAME_ITERATIONS, stall: float = FRAME_STALL
    ) -> None:
        self.body = body
        self.ik = ScipyIK(
            restarts=0,
            polish=False,
            comfort_iterations=0,
            max_iterations=iterations,
            # Not rooted at a foot: the descent may start where the feet are off their
            # places (a guided seed), and the constraint rows bring them back.
            rooted=False,
            stall=stall,
        )

    def constraints(self, stance: Stance, field: CapsuleField | None) -> list:
        """The standing constraints of one frame (module docstring)."""
        feet = FeetFixed() if len(stance.sides) == 2 else FeetFixed(sides=stance.sides)
        balance = (
            Balance(MOVING_MARGIN)
            if stance.polygon is None
            else Balance(MOVING_MARGIN, polygon=stance.polygon)
        )
        out = [feet, balance, JointLimits()]
        if field is not None:
            out.append(BodyClearance("clearance", field, margin=FRAME_CLEARANCE))
        return out

    def solve(
        self,
        q: np.ndarray,
        goals: Sequence[Goal],
        stance: Stance,
        field: CapsuleField | None,
        extra_active: Sequence[int | str] = (),
        start: np.ndarray | None = None,
        anchors: dict[str, np.ndarray] | None = None,
        rate: np.ndarray | None = None,
    ) -> FrameSolution:
        """The posture meeting ``goals`` under ``stance`` after the previous frame's ``q``
        (the standing feet stay where ``q`` has them), the descent starting from ``start``
        (default ``q``); ``start`` itself when no goal runs. ``anchors`` holds, per standing
        foot, where its three sole points stand (3, 3) [m] since its stance began: they are
        held there, not where ``q`` has them, so that no drift adds up over the frames.
        ``rate`` bounds each parameter's change from ``q`` in this frame ([rad] or [m]): the
        joint limits narrowed to what a person's joints can do in a frame, so that no goal can
        make the figure jump. A problem the positioner cannot take comes back unmet, with
        ``q`` unchanged.
        """
        started = time.perf_counter()
        if not goals:
            return FrameSolution(np.array(q if start is None else start, dtype=float), None, 0.0)
        try:
            problem = placement_problem(
                self.body,
                list(goals),
                self.constraints(stance, field),
                seed=q,
                extra_active=list(extra_active),
            )
        except ProblemError as exc:
            seconds = time.perf_counter() - started
            return FrameSolution(np.array(q, dtype=float), None, seconds, failure=str(exc))
        if anchors:
            feet = {
                side: (joint, offsets, anchors.get(side, targets))
                for side, (joint, offsets, targets) in problem.feet.items()
            }
            problem = replace(problem, feet=feet)
        if rate is not None:
            active = list(problem.active)
            here = np.asarray(q, dtype=float)[active]
            lower = np.minimum(np.maximum(problem.lower, here - rate[active]), problem.upper)
            upper = np.maximum(np.minimum(problem.upper, here + rate[active]), lower)
            lower.setflags(write=False)
            upper.setflags(write=False)
            problem = replace(problem, lower=lower, upper=upper)
        if start is not None:  # the feet and the polygon stay q's; the descent starts here
            first = np.array(start, dtype=float)
            if rate is not None:  # no parameter, moved by the goals or not, jumps
                first = np.clip(first, q - rate, q + rate)
            first[list(problem.active)] = np.clip(
                first[list(problem.active)], problem.lower, problem.upper
            )
            first.setflags(write=False)
            problem = replace(problem, seed=first)
        placement = self.ik.solve(problem)
        seconds = time.perf_counter() - started
        return FrameSolution(placement.posture, placement, seconds, feet=problem.feet)
