"""Benchmark: one evaluation of the positioner's potentials (paper §3.2–3.3), the cost that
every descent iteration and every executed frame pays.

Prints one JSON object (progress goes to stderr). For a few representative placement problems
in the ``floor_object`` example's scene (a parcel on the floor, 0.55 m ahead) it gives the median
milliseconds of

- ``evaluate_ms``: :meth:`~posplan.solvers.potentials.Potentials.evaluate` with Jacobians;
- ``residuals_ms``: the same without Jacobians (a trial step's evaluation);
- ``update_ms``: the forward kinematics of the moving joints alone
  (:meth:`~posplan.solvers.active_kinematics.ActiveKinematics.update`);
- ``build_ms``: building the :class:`~posplan.solvers.potentials.Potentials` (once per problem;
  an execution builds one per frame),

and ``walk_ms``, one :func:`~posplan.body.kinematics.walk` of the whole figure without the
fingers. The problems are those of an executed frame (a hand goal, the balancing joints
active, the feet fixed, the balance, the joint limits and every capsule's clearance from the
scene), the same with four goals, with the grasp's contact, rooted at the left foot (the
planning positioner's formulation) and an arm alone (the rest of the figure static).

Each problem is evaluated at ``--postures`` postures, half near its seed (standing) and half
near a stoop over the parcel, drawn with a fixed seed, in turn (so that no evaluation finds
its posture already computed), ``--repeats`` times. The times are the process's CPU time,
so that other processes on a busy machine count as little as they can.
``--dump FILE`` also writes every evaluation's residuals and Jacobians (a pickle) so that two
versions of the code can be compared number for number. It measures only: it is never part of
the test run's pass or fail. Run it with ``python benchmarks/evaluate.py`` (under a minute).
"""

from __future__ import annotations

import argparse
import json
import pickle
import platform
import statistics
import sys
import time
from functools import partial
from math import radians
from pathlib import Path

import numpy as np

from posplan.body.kinematics import NUMPY, walk
from posplan.pipeline.task_loading import load_task
from posplan.solvers.body_clearance import scene_capsule_field
from posplan.solvers.goals import (
    Balance,
    BodyClearance,
    FeetFixed,
    JointLimits,
    PointGoal,
    VectorGoal,
)
from posplan.solvers.potentials import Potentials
from posplan.solvers.problem import placement_problem
from posplan.world.environment import Environment
from posplan.world.grasp import grasp_contact

TASK = Path(__file__).resolve().parents[1] / "examples" / "floor_object" / "task.toml"
#: Where the figure stands [m]: 0.55 m short of the parcel's centre, within a bend's reach.
STANDING = (0.45, 0.0)
#: The joints an executed frame moves besides the goals' chains (the legs and the pelvis).
BALANCING = ("Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot")


def log(message: str) -> None:
    print(f"[evaluate] {message}", file=sys.stderr, flush=True)


def problems(env: Environment) -> dict[str, tuple[object, bool]]:
    """The benchmark's problems by name, each with whether it is rooted at a foot."""
    body, q = env.body, env.q
    field = scene_capsule_field(env.geometry)
    contact = grasp_contact(env.scene, body, "parcel", "left_hand")
    held = scene_capsule_field(env.geometry, contact)

    def standing(f) -> list:
        return [FeetFixed(), Balance(0.005), JointLimits(), BodyClearance("clearance", f, 0.005)]

    hand = PointGoal("left_hand", (0.93, 0.06, 0.18))  # just above the parcel's near edge
    four = [
        hand,
        PointGoal("right_hand", (0.6, -0.25, 0.7)),
        VectorGoal("left_palm_vector", (0.0, 0.0, -1.0)),
        VectorGoal("view_vector", (0.8, 0.0, -0.6)),
    ]
    frame = placement_problem(body, [hand], standing(field), seed=q, extra_active=BALANCING)
    arm = [JointLimits(), BodyClearance("clearance", field, 0.005)]
    return {
        "frame": (frame, False),
        "frame_four_goals": (
            placement_problem(body, four, standing(field), seed=q, extra_active=BALANCING),
            False,
        ),
        "frame_grasping": (
            placement_problem(body, [hand], standing(held), seed=q, extra_active=BALANCING),
            False,
        ),
        "rooted": (frame, True),
        "arm": (placement_problem(body, [hand], arm, seed=q), False),
    }


#: A stoop over the parcel [deg]: its capsules near enough for the clearance rows to count.
STOOP = {
    "torso.flexion": 80.0,
    "LeftArm.flexion": 60.0,
    "RightArm.flexion": 60.0,
    **{f"{side}{part}.flexion": 30.0 for side in ("Left", "Right") for part in ("UpLeg", "Leg")},
}


def postures(problem, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``count`` active values within the bounds: half near the seed's (standing), half near
    :data:`STOOP` (several capsules within the clearance rows' reach of the parcel).
    """
    body, active = problem.body, list(problem.active)
    stoop = problem.seed.copy()
    for name, value in STOOP.items():
        stoop[body.param_index[name]] = radians(value)
    centres = [problem.seed[active], stoop[active]]
    return [
        np.clip(centres[k % 2] + rng.normal(0.0, 0.05, len(active)), problem.lower, problem.upper)
        for k in range(count)
    ]


def median_ms(call, xs: list[np.ndarray], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        for x in xs:
            t = time.process_time()
            call(x)
            times.append(time.process_time() - t)
    return 1000.0 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--postures", type=int, default=20, help="postures per problem")
    parser.add_argument("--repeats", type=int, default=20, help="passes over the postures")
    parser.add_argument("--dump", type=Path, help="write every evaluation's terms (pickle)")
    args = parser.parse_args()
    env = Environment.from_task(load_task(TASK)).moved(STANDING)
    rng = np.random.default_rng(15)
    report: dict[str, object] = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "postures": args.postures,
        "repeats": args.repeats,
    }
    dumped: dict[str, list] = {}
    per_problem: dict[str, dict[str, float]] = {}
    for name, (problem, rooted) in problems(env).items():
        log(name)
        xs = postures(problem, args.postures, rng)
        builds = []
        for _ in range(args.repeats):
            t = time.process_time()
            pot = Potentials(problem, rooted=rooted)
            builds.append(time.process_time() - t)
        pot.evaluate(xs[0])  # warm-up: any per-shape set-up happens here
        per_problem[name] = {
            "active": len(problem.active),
            "evaluate_ms": round(median_ms(pot.evaluate, xs, args.repeats), 4),
            "residuals_ms": round(
                median_ms(partial(pot.evaluate, jacobians=False), xs, args.repeats), 4
            ),
            "update_ms": round(median_ms(pot.kin.update, xs, args.repeats), 4),
            "build_ms": round(1000.0 * statistics.median(builds), 4),
        }
        if args.dump:
            fresh = Potentials(problem, rooted=rooted)
            dumped[name] = [
                [(t.name, t.r, t.J, t.g, t.G) for t in fresh.evaluate(x, jacobians=jac)]
                for x in xs
                for jac in (True, False)
            ]
    report["problems"] = per_problem
    body = env.body
    theta = body.coupling @ env.q
    thetas = [theta + rng.normal(0.0, 0.1, len(theta)) for _ in range(args.postures)]
    joints = range(body.body_joints)
    report["walk_ms"] = round(median_ms(lambda t: walk(body, t, NUMPY, joints), thetas, 20), 4)
    if args.dump:
        args.dump.write_bytes(pickle.dumps(dumped))
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
