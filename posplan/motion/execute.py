"""Execution with feedback: the chart becomes continuous motion (paper §3.1, the execution box
of figure 3 and the paragraph before §3.2; DESIGN.md §2 and §10).

:func:`execute` runs the chart's primitive motions frame by frame (``fps`` frames a second):
the motions whose intervals overlap run at the same time, each along its track
(:mod:`posplan.motion.tracks`, :mod:`posplan.motion.stepping`), and the positioner solves each
frame's posture with every running goal and the standing constraints, warm-started from the
frame before (:mod:`posplan.motion.frame_solve`). Every frame is watched
(:mod:`posplan.motion.monitor`); when one is in trouble, execution goes back a few frames
(the look-ahead: trouble is seen that many frames before it would happen) and invokes a new
planning cycle from there (:mod:`posplan.motion.replanning`): a collision-avoiding goal for
the part in danger with the primary goal disabled until it is met, or, when that finds
nothing, a path in joint space. The new motions replace the old ones from that time on.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from posplan.body import Pose
from posplan.body.joint_speeds import peak_speeds
from posplan.motion.executed import Cycle, Execution, Frame
from posplan.motion.floor_field import with_floor
from posplan.motion.footsteps import FootPlacement, FootstepError
from posplan.motion.frame_solve import FRAME_CLEARANCE, FrameSolver, Stance
from posplan.motion.guide import Guide
from posplan.motion.holding import Holding
from posplan.motion.monitor import SPEED_SHARE, check_frame, off_the_floor, too_fast, trouble
from posplan.motion.schedule import Motion
from posplan.motion.step_reach import walk_long_steps
from posplan.motion.stepping import (
    StepTrack,
    WalkTrack,
    facing_after,
    heading_of,
    landing_heading,
    soles,
    start_step,
    start_walk,
)
from posplan.motion.tracks import Track, start_track
from posplan.motion.walk_room import walk_round_cramped
from posplan.solvers.goals import Goal, PointGoal
from posplan.world.environment import Environment

#: Frames a second of the executed motion, by default.
DEFAULT_FPS = 30
#: How many frames ahead trouble is seen: execution goes back this many frames to replan.
LOOKAHEAD = 4
#: Weight of the key postures' pelvis as a goal (:mod:`posplan.motion.guide`): a hint.
GUIDE_WEIGHT = 0.3
#: Its tolerance [m]: never what keeps a frame's solve going once its motions' goals are met.
GUIDE_TOLERANCE = 1.0
#: The joints every frame may move besides the goals' chains, so that the legs and the pelvis
#: keep the balance while a part moves (§3.3).
BALANCING_JOINTS = (
    "Hips",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
)


@dataclass(frozen=True)
class ExecutionBudgets:
    """Bounds on one execution: replanning ``cycles``, compute ``seconds`` [s] and frames
    (``frames``: the chart's length and every replanning's delay together).
    """

    cycles: int = 12
    seconds: float = 120.0
    frames: int = 20_000


class Executor:
    """The state of one execution (see :func:`execute`)."""

    def __init__(
        self,
        env: Environment,
        motions: Sequence[Motion],
        fps: float,
        budgets: ExecutionBudgets,
        seed: int,
        keys: Sequence[tuple[float, np.ndarray]] = (),
    ) -> None:
        self.env, self.body = env, env.body
        self.schedule: list[Motion] = list(motions)
        self.fps, self.dt, self.budgets, self.seed = float(fps), 1.0 / float(fps), budgets, seed
        self.solver = FrameSolver(self.body)
        self.speeds = peak_speeds(self.body)
        self.rate = SPEED_SHARE * self.speeds * self.dt  # the most a parameter moves in a frame
        self.holding = Holding(env)
        self.guide = Guide(self.body, keys, self.schedule)
        self.tracks: dict[int, Track] = {}
        self.steps: dict[int, StepTrack | WalkTrack] = {}
        self.paths: dict[int, Callable[[float], tuple[list[int], np.ndarray]]] = {}
        self.height_only: set[int] = set()
        self.keyed_paths: set[int] = set()  # motions replanned to go the key postures' way
        self.anchors: dict[str, np.ndarray] = {}  # each standing foot's sole points [m]
        self.anchored: list[dict[str, np.ndarray]] = []  # the anchors at each frame
        self.frames: list[Frame] = []
        self.poses: list[Pose] = []
        self.cycles: list[Cycle] = []
        self.solve_seconds: list[float] = []
        self.solve_evaluations: list[int] = []
        self.barrier = 0  # frames before it belong to an earlier cycle: never undone
        self.attempts: dict[tuple[str, int | str], int] = {}
        self.walked: set[int] = set()  # the steps found too long and walked instead

    # -- the loop ---------------------------------------------------------------------------

    def run(self) -> Execution:
        from posplan.motion.replanning import replan

        started = time.perf_counter()
        pose = self.env.pose
        self._record(0.0, pose, Stance(), ())
        status, reason = "complete", None
        k = 0
        while k * self.dt < self.end() - 1e-9:
            k += 1
            if k > self.budgets.frames or time.perf_counter() - started > self.budgets.seconds:
                status, reason = "stopped", "execution ran out of its budget"
                break
            t = (
                min(k * self.dt, self.end())
                if (k + 1) * self.dt > self.end() + 1e-9
                else k * self.dt
            )
            walk_long_steps(self, self.frames[-1].time, t)
            walk_round_cramped(self, self.frames[-1].time, t)
            pose, stance, running, found = self._frame(t, self.poses[-1])
            if found is None:
                self._record(t, pose, stance, running)
                continue
            if found.back_to is not None and found.back_to <= self.barrier:
                # The trouble began in frames an earlier cycle settled: they are not undone,
                # so the motion ends before them, every frame kept a sound one.
                self._cut_at(found.back_to)
                status, reason = "stopped", f"at {t:.2f} s {found.detail}, in settled frames"
                break
            if len(self.cycles) >= self.budgets.cycles:
                status, reason = "stopped", f"at {t:.2f} s {found.detail}; replanned too often"
                break
            back = max(self.barrier, len(self.frames) - LOOKAHEAD)
            if found.back_to is not None:
                back = max(self.barrier, min(back, found.back_to - LOOKAHEAD))
            while back > self.barrier and self.frames[back].support != "both":
                back -= 1  # replan from both feet on the floor, not mid-step
            del self.frames[back + 1 :], self.poses[back + 1 :], self.anchored[back + 1 :]
            self.anchors = {side: a.copy() for side, a in self.anchored[back].items()}
            t_back = self.frames[back].time
            self._forget_after(t_back)
            cycle = replan(self, found, t_back, pose)
            self.cycles.append(cycle)
            self.barrier = len(self.frames) - 1
            if not cycle.ok:
                if found.back_to is not None:  # no frame known to be bad is kept
                    self._cut_at(found.back_to)
                # The cycle's reason begins with the trouble it met: said once.
                why = (
                    cycle.reason
                    if cycle.reason.startswith(found.detail)
                    else (f"{found.detail}; {cycle.reason}")
                )
                status, reason = "stopped", f"at {t:.2f} s {why}"
                break
            k = len(self.frames) - 1
        return Execution(
            self.body,
            self.fps,
            self.frames,
            self.schedule,
            self.cycles,
            status,
            reason,
            time.perf_counter() - started,
            self.solve_seconds,
            self.solve_evaluations,
        )

    def _cut_at(self, k: int) -> None:
        """The frames from frame ``k`` on dropped (the first is always kept)."""
        del self.frames[max(1, k) :], self.poses[max(1, k) :], self.anchored[max(1, k) :]

    def end(self) -> float:
        return max((m.end for m in self.schedule), default=0.0)

    def running(self, t: float) -> list[Motion]:
        """The motions that run at some time in (t − dt, t]."""
        return [
            m
            for m in self.schedule
            if m.start < t - 1e-9
            and m.end > t - self.dt + 1e-9
            and m.end > m.start + 1e-9
            and m.part is not None
        ]

    def _frame(self, t: float, before: Pose):
        """One frame at ``t`` from the figure ``before``: its pose, stance, running motions and
        the trouble found in it (None when none).
        """
        running = self.running(t)
        goals: list[Goal] = []
        lag: dict[int, float] = {}
        parts: dict[int, str] = {}
        vectors, ending = set(), set()
        step = self._step_at(running, t, before)
        stance = step.stance(t, before) if step is not None else Stance()
        if stance.polygon is None:  # the standing soles, as the plan stands them
            corners = tuple((float(x), float(y)) for x, y in soles(before, stance.sides))
            stance = Stance(stance.sides, corners)
        pelvis_base = None
        q = before.q
        for m in running:
            if m.index not in self.tracks and m.index not in self.steps:
                self.guide.begin(m, before.q)
        start = self.guide.seed(before.q, t, self.dt, running)
        for m in running:
            if m.index in self.paths:
                params, values = self.paths[m.index](t)
                q = q.copy()
                q[params] = values
                start = q
                continue
            if m.primitive in ("step", "walk"):
                continue
            track = self.tracks.get(m.index)
            if track is None:
                track = self._start_track(m, before)
            if step is not None and m.part == "pelvis" and m.primitive == "move":
                pelvis_base = track.target(t, before)
                continue
            goals.append(track.goal(min(t, m.end), before))
            parts[m.index] = str(m.part)
            if track.is_vector:
                vectors.add(m.index)
            if t >= m.end - 1e-9:
                ending.add(m.index)
        step_goals = step.goals(t, pelvis_base) if step is not None else []
        goals += step_goals
        guided = self.guide.point("pelvis", t, running)
        if step is None and guided is not None and "pelvis" not in parts.values():
            target = tuple(float(v) for v in guided)
            goals.append(
                PointGoal(
                    "pelvis", target, weight=GUIDE_WEIGHT, tolerance=GUIDE_TOLERANCE, name="guide"
                )
            )
        on_path = any(m.index in self.paths for m in running)
        if not goals and not on_path:  # nothing to solve: the feet and pelvis stay put
            start = np.where(self.guide.lower_body, before.q, start)
        field = self.holding.field(self.schedule, t)
        swinging = [side for side in ("left", "right") if side not in stance.sides]
        if swinging:  # the floor is part of the scene for a foot off it
            field = with_floor(field, swinging, FRAME_CLEARANCE)
        anchors = {side: a for side, a in self.anchors.items() if side in stance.sides}
        solution = self.solver.solve(
            q, goals, stance, field, BALANCING_JOINTS, start, anchors, self.rate
        )
        if solution.standing and solution.feet:
            for side, (_, _, targets) in solution.feet.items():
                if side not in self.anchors:  # a stance begins where the sole stands
                    self.anchors[side] = np.array(targets, dtype=float)
        for side in [s for s in self.anchors if s not in stance.sides]:
            del self.anchors[side]
        self.solve_seconds.append(solution.seconds)
        work = solution.placement.evaluations if solution.placement is not None else 0
        self.solve_evaluations.append(int(work))
        # A posture that breaks a standing constraint is not taken: the figure holds still,
        # and the monitor sees the goals fall behind. A joint-space path's own posture was
        # checked when it was planned (the feet, balance, clearance): it is kept instead.
        solved = solution.q if solution.standing else (start if on_path else before.q)
        q = self.holding.fingers(self.body, solved, self.schedule, t)
        pose = Pose(self.body, q)
        for index in parts:
            m = self.schedule[index]
            lag[index] = self.tracks[index].error(min(t, m.end), pose)
        feet = [g for g in step_goals if isinstance(g, PointGoal) and g.point != "pelvis"]
        if step is not None and feet:  # the swing foot on its arc
            lag[step.motion.index] = max(
                float(np.linalg.norm(pose.point(g.point) - np.asarray(g.target))) for g in feet
            )
            parts[step.motion.index] = f"{step.side}_foot"
            if step.landing(t):  # the foot is to be down now: within the miss, not the lag
                ending.add(step.motion.index)
        polygon = np.array(stance.polygon) if stance.polygon else None
        if polygon is None:
            polygon = soles(pose, stance.sides)
        check = check_frame(pose, self.holding.field(self.schedule, t, pose), polygon, lag)
        postural = frozenset(
            i for i in parts if self.schedule[i].pivot in ("toes", "feet") and i not in vectors
        )
        found = trouble(
            check, parts, frozenset(vectors), frozenset(ending), solution.message, postural
        )
        if found is None:
            found = too_fast(before.q, pose.q, self.speeds, self.dt, parts, running)
        if found is None:
            found = off_the_floor(pose, stance.sides, parts, running)
        if found is None:
            found = self.holding.deeper_on_the_way(
                running, self.schedule, pose, self.poses[self.barrier :], self.barrier
            )
        self._last_check = check
        return pose, stance, running, found

    def _start_track(self, m: Motion, before: Pose) -> Track:
        """The track of ``m`` from the figure ``before`` (a whole-figure move that ends in a
        key posture, or a move replanned so, goes the key postures' way; a rise out of a
        crouch is a height goal).
        """
        key_goal = self.guide.key_goal(m, before)
        if key_goal is not None:  # the planner's own answer to the goal, where it is clear
            m = replace(m, point=key_goal)
        approach = self.holding.approach(self.schedule, m, before)
        lift = self.holding.lift_height(m)
        track = self.tracks[m.index] = start_track(m, before, lift, approach)
        track.height_only = m.index in self.height_only
        # A reach with a final approach goes the key postures' way to its pre-grasp point.
        guided = m.index in self.keyed_paths or approach is not None
        whole_figure = m.pivot in ("toes", "feet") or guided
        if whole_figure and m.primitive == "move" and self.guide.guided(m):
            part = str(m.part)
            track.path = lambda at: self.guide.point(part, at, [m])
        return track

    def _step_at(self, running: list[Motion], t: float, before: Pose) -> StepTrack | None:
        """The step running at ``t`` (a step's, or a walk's current step), started from
        ``before`` when it is new.
        """
        for m in running:
            if m.primitive == "step" and m.point is not None and m.side is not None:
                track = self.steps.get(m.index)
                if track is None:
                    goal = FootPlacement(
                        m.side, (m.point[0], m.point[1]), landing_heading(self.schedule, m, before)
                    )
                    track = self.steps[m.index] = start_step(m, before, m.start, m.end, goal)
                return track  # type: ignore[return-value]
            if m.primitive == "walk":
                walk = self.steps.get(m.index)
                if walk is None:
                    try:
                        facing = heading_of(m.direction) if m.direction else None
                        walk = start_walk(m, before, facing or facing_after(self.schedule, m))
                    except FootstepError:
                        continue
                    self.steps[m.index] = walk
                return walk.track_at(t, before)  # type: ignore[union-attr]
        return None

    def _forget_after(self, t: float) -> None:
        """Drop the tracks of motions that start after ``t`` (they start again, from the
        posture they find then).
        """
        for store in (self.tracks, self.steps):
            for index in [i for i in store if self.schedule[i].start >= t - 1e-9]:
                del store[index]

    def _record(self, t: float, pose: Pose, stance: Stance, running: Sequence[Motion]) -> None:
        check = getattr(self, "_last_check", None)
        if not self.frames or check is None:
            check = check_frame(pose, self.holding.field(self.schedule, t), soles(pose), {})
        self.frames.append(
            Frame(
                t,
                pose.q.copy(),
                stance.name,
                check.margin,
                check.clearance,
                self.holding.held(pose, self.schedule, t),
                tuple(m.index for m in running),
            )
        )
        self.poses.append(pose)
        self.anchored.append({side: a.copy() for side, a in self.anchors.items()})


def execute(
    env: Environment,
    motions: Sequence[Motion],
    *,
    fps: float = DEFAULT_FPS,
    budgets: ExecutionBudgets | None = None,
    seed: int = 0,
    keys: Sequence[tuple[float, np.ndarray]] = (),
) -> Execution:
    """Execute ``motions`` (the chart, :func:`~posplan.motion.schedule.scheduled_motions`)
    for the figure and scene of ``env`` (module docstring). Trouble that replanning cannot
    clear ends the motion early: the answer's ``status`` is ``stopped`` with the reason, and
    its frames run up to where the motion was still good. ``keys`` are the plan's key
    postures ((time [s], posture)), the start first: the guide the frames move along
    (:mod:`posplan.motion.guide`).
    """
    if not fps > 0 or not np.isfinite(fps):
        raise ValueError(f"fps: expected a positive number of frames a second, got {fps}")
    return Executor(env, motions, fps, budgets or ExecutionBudgets(), seed, keys).run()
