"""The seeds and the held joints the discrete search tries, and the reaching alternatives as
search modes (paper §2.2 rules 4 and 6, §3.2 figure 6, §4's weak waist).

Without a mode, the search tries every seed in comfort order: for a low goal it bends first,
then squats and bends (§2.2 rule 6), each seed first without the head's clearance (a
collision then turns the body, figures 4–5) and then with it. A *mode* is one alternative of
``reaching.rules``, so that the planner's rule-driven choice (stretch, bend, squat, squat and
bend) is what the positioner computes:

- ``stretch``: the arm alone, about the shoulder, the body standing as it is;
- ``bend``: the whole body about the toes, the knees held nearly straight;
- ``squat``: the whole body about the toes, the torso held in its comfortable flexion;
- ``squat-and-bend``: the whole body, free.

Angles are radians.
"""

from __future__ import annotations

import numpy as np

from posplan.body import Body

#: Seeds for a goal below half the pelvis's standing height: (name, knee flexion, torso
#: flexion) [rad]. The figure bends first (§2.2 rule 6), then squats and bends.
LOW_SEEDS = (("bend", 0.3, 1.2), ("squat and bend", 1.6, 0.6))
#: A squat with the torso held in its comfortable range: what ``weak-waist`` tries first
#: ("bending avoided as much as possible": where a squat cannot reach, it bends).
WEAK_WAIST_SEED = ("squat", 2.0, 0.15)
STANDING_SEED = ("standing", 0.0, 0.0)
#: The largest knee flexion of a bend at the pelvis [rad] (20°): the knees unlocked, not bent.
KNEES_STRAIGHT = 0.35
#: The largest hip flexion with the knees that straight [rad] (80°): the hamstrings stop the
#: hip short of its range with the knee flexed (120°, reference §4a), as a straight-leg raise
#: shows (approx.).
HIP_STRAIGHT_LEG = 1.40
#: The reaching alternatives the search can be restricted to, in reaching.rules' order.
MODES = ("stretch", "bend", "squat", "squat-and-bend")

#: mode -> (the seeds, what is held).
_MODE_SEEDS: dict[str, tuple[tuple[tuple[str, float, float], ...], tuple[str, ...]]] = {
    "stretch": ((STANDING_SEED,), ()),
    "bend": ((LOW_SEEDS[0],), ("knees",)),
    "squat": ((WEAK_WAIST_SEED, ("squat", 1.2, 0.1)), ("torso",)),
    "squat-and-bend": (LOW_SEEDS, ()),
}


def pivot_of(mode: str | None, hand: str) -> str:
    """The pivot the hand's goal moves about in ``mode``: the shoulder when stretching, else
    the toes (the whole body, feet fixed).
    """
    return f"{hand.split('_')[0]}_shoulder" if mode == "stretch" else "toes"


def stages(body: Body, goal: np.ndarray, profile: str | None, mode: str | None = None):
    """(seed name, knee [rad], torso [rad], head guarded, held joints) in the order the
    search tries them: each seed first without the head's clearance, then with it, the most
    lowered first (the positioner keeps the head out while it squats and bends, figure 6).
    ``weak-waist`` puts its squat, the torso held, before all of them.
    """
    if mode is not None:
        seeds, held = _MODE_SEEDS[mode]
        if mode != "stretch" and goal[2] >= 0.5 * float(body.neutral_positions[0][2]):
            seeds = (STANDING_SEED, *seeds)  # a goal above the knees: start upright
    else:
        pelvis = float(body.neutral_positions[0][2])
        seeds = LOW_SEEDS if goal[2] < 0.5 * pelvis else (STANDING_SEED,)
        held = ()
    out = [(*s, False, held) for s in seeds] + [(*s, True, held) for s in reversed(seeds)]
    if profile == "weak-waist" and mode in (None, "squat-and-bend"):
        out.insert(0, (*WEAK_WAIST_SEED, False, ("torso",)))
    return out


def held_bounds(body: Body, held: tuple[str, ...]) -> list[tuple[int, float, float]]:
    """(parameter index, lower, upper) [rad] for the joints ``held`` names."""
    i = body.param_index
    out = []
    if "torso" in held:
        k = i["torso.flexion"]
        out.append((k, float(body.comfort_lower[k]), float(body.comfort_upper[k])))
    if "knees" in held:
        for side in ("Left", "Right"):
            k = i[f"{side}Leg.flexion"]
            out.append((k, float(body.lower[k]), KNEES_STRAIGHT))
            k = i[f"{side}UpLeg.flexion"]
            out.append((k, float(body.lower[k]), HIP_STRAIGHT_LEG))
    return out
