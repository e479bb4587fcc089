"""Reachable hand targets for ``benchmarks/ik.py`` (paper §3.2): the whole figure's targets
come from witness postures that meet every constraint, so every target can be reached.
"""

from __future__ import annotations

import numpy as np

#: Success threshold on the hand's final position error [m].
TOLERANCE = 1e-3
#: The arm's degrees of freedom, in chain order, that pivot ``shoulder`` must select.
ARM = tuple(
    "LeftArm.flexion LeftArm.abduction LeftArm.medial_rotation LeftForeArm.flexion "
    "LeftForeArmRoll.pronation LeftHand.flexion LeftHand.radial_deviation".split()
)
#: The upper-body parameters a body witness draws uniformly within their limits.
UPPER = (
    *"torso.flexion torso.left_bend torso.left_rotation LeftShoulder.elevation "
    "LeftShoulder.protraction".split(),
    *ARM,
)
#: Where the left hand reaches on the floor plan [m]: forward x and leftward y.
BOX_X, BOX_Y = (0.2, 0.6), (0.0, 0.4)
#: Most draws a body witness may take per accepted target before the script gives up.
MAX_DRAWS = 3000


def hand_problem(body, target, arm: bool):
    """The left hand at ``target`` [m]: the arm alone under its limits, or the whole figure
    from the toes with the default constraints (feet fixed, balance, joint limits).
    """
    from posplan.solvers import problem as pp
    from posplan.solvers.goals import JointLimits, PointGoal

    goal = PointGoal("left_hand", tuple(map(float, target)),
                     pivot="shoulder" if arm else "toes", tolerance=TOLERANCE)  # fmt: skip
    return pp.placement_problem(body, [goal], *([[JointLimits()]] if arm else []))


# -- the whole figure ---------------------------------------------------------------------


def height_classes(body) -> dict[str, tuple[float, float]]:
    """Each class's band of hand heights [m]: the knee and shoulder from the neutral figure."""
    from posplan.body import Pose

    pose = Pose(body, body.neutral(), hands=False)
    knee = float(pose.positions[body.joint("LeftLeg")][2])
    shoulder = float(pose.point("left_shoulder")[2])
    return {"floor": (0.03, 0.08), "knee": (knee - 0.05, knee + 0.05),
            "shoulder": (shoulder - 0.05, shoulder + 0.05), "overhead": (1.9, 2.1)}  # fmt: skip


def _witness(body, rng: np.random.Generator, z: float, squat: float) -> np.ndarray | None:
    """A posture with both feet where neutral has them and the left hand at height ``z``.

    Both legs bend alike in the sagittal plane: the shank leans by the dorsiflexion κ, the
    knee flexes by f₂, so the hip joint (on the pelvis's y axis) sits where the two segments
    end and the foot stays flat. The upper body is drawn within its limits; the pelvis pitch,
    a rotation about the hip axis that the hip flexion undoes for the thighs, is then solved in
    closed form to put the hand at ``z``. None when no pitch within the limits does.
    """
    from posplan.body import Pose

    p, q = body.param_index, body.neutral()
    ankle = Pose(body, q, hands=False).positions[body.joint("LeftFoot")]
    thigh, shank = -body.offsets[body.joint("LeftLeg")][2], -body.offsets[body.joint("LeftFoot")][2]
    kappa, f2 = rng.uniform(-0.3, 0.35), rng.uniform(0.0, squat)
    tau = kappa - f2  # the thigh's lean from the vertical
    hip = (ankle[0] + shank * np.sin(kappa) + thigh * np.sin(tau),
           ankle[2] + shank * np.cos(kappa) + thigh * np.cos(tau))  # fmt: skip
    q[p["Hips.x"]], q[p["Hips.z"]] = hip
    upper = [p[n] for n in UPPER]
    q[upper] = rng.uniform(body.lower[upper], body.upper[upper])
    for side in ("Left", "Right"):
        q[p[f"{side}Leg.flexion"]], q[p[f"{side}Foot.dorsiflexion"]] = f2, kappa
    v = Pose(body, q, hands=False).point("left_hand") - np.array([hip[0], 0.0, hip[1]])
    rho = float(np.hypot(v[0], v[2]))
    if abs(z - hip[1]) > rho:
        return None
    beta = np.arctan2(v[0], v[2])  # pitch φ turns (vx, vz) to height ρ cos(φ + β)
    flex = p["LeftUpLeg.flexion"]
    pitches = [float((s * np.arccos((z - hip[1]) / rho) - beta + np.pi) % (2 * np.pi) - np.pi)
               for s in (1.0, -1.0)]  # fmt: skip
    pitches = [phi for phi in pitches
               if body.lower[p["Hips.pitch"]] <= phi <= body.upper[p["Hips.pitch"]]
               and body.lower[flex] <= phi - tau <= body.upper[flex]]  # fmt: skip
    if not pitches:
        return None
    phi = pitches[int(rng.integers(len(pitches)))]
    q[p["Hips.pitch"]] = phi
    for side in ("Left", "Right"):
        q[p[f"{side}UpLeg.flexion"]] = phi - tau
    return q


def body_targets(body, per_class: int, seed: int) -> tuple[list[tuple[str, np.ndarray]], dict]:
    """``per_class`` reachable hand targets per height class, from witness postures."""
    from posplan.body import Pose
    from posplan.solvers.placement import judge

    rng = np.random.default_rng(seed)
    out: list[tuple[str, np.ndarray]] = []
    draws: dict[str, int] = {}
    for cls, (lo, hi) in height_classes(body).items():
        got, draws[cls] = 0, 0
        while got < per_class:
            draws[cls] += 1
            if draws[cls] > MAX_DRAWS * per_class:
                raise SystemExit(f"body: found only {got} {cls} targets in {draws[cls]} draws")
            q = _witness(body, rng, rng.uniform(lo, hi), 1.5 if cls in ("floor", "knee") else 0.5)
            if q is None:
                continue
            pose = Pose(body, q, hands=False)
            hand = pose.point("left_hand")
            if not (BOX_X[0] <= hand[0] <= BOX_X[1] and BOX_Y[0] <= hand[1] <= BOX_Y[1]):
                continue
            verdict = judge(hand_problem(body, hand, False), q, "witness", pose)
            if "feet fixed" in verdict.failed or "left_hand" in verdict.failed:
                raise SystemExit(f"body: a witness posture is wrong: {verdict.message}")
            if verdict.ok:
                out.append((cls, hand))
                got += 1
    return out, draws
