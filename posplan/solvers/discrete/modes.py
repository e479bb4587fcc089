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

Each rule of the reaching alternatives names the mode that computes its posture in its
metadata (``posture = squat``). What an agent's profiles do to the search is read from the
program, never from a profile's name: :func:`mode_penalties` gives, for each mode, how much
the profiles raised the comfort cost of its rules (paper §2.2 rule 6, §4). Where the search
is free (no mode, or ``squat-and-bend``), it first tries each held posture (bend, squat) that
the profiles penalise less than the free one, the least penalised first: an agent whose
bending is made dearer (``weak-waist``) squats with the torso held before it bends.

Angles are radians; penalties are in comfort-cost units.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from posplan.body import Body
from posplan.compiler.profiles import apply_profiles
from posplan.compiler.program import Program
from posplan.compiler.writer import term_text
from posplan.errors import UsageError

#: Seeds for a goal below half the pelvis's standing height: (name, knee flexion, torso
#: flexion) [rad]. The figure bends first (§2.2 rule 6), then squats and bends.
LOW_SEEDS = (("bend", 0.3, 1.2), ("squat and bend", 1.6, 0.6))
#: A deep squat, tried with the torso held in its comfortable range: the squat mode's first
#: seed, and what the free search tries first for an agent whose bending the profiles make
#: dearer than squatting ("bending avoided as much as possible", §4).
DEEP_SQUAT_SEED = ("squat", 2.0, 0.15)
STANDING_SEED = ("standing", 0.0, 0.0)
#: The largest knee flexion of a bend at the pelvis [rad] (20°): the knees unlocked, not bent.
KNEES_STRAIGHT = 0.35
#: The largest hip flexion with the knees that straight [rad] (80°): the hamstrings stop the
#: hip short of its range with the knee flexed (120°, reference §4a), as a straight-leg raise
#: shows (approx.).
HIP_STRAIGHT_LEG = 1.40
#: The reaching alternatives the search can be restricted to, in reaching.rules' order.
MODES = ("stretch", "bend", "squat", "squat-and-bend")
#: The mode in which nothing is held: the search's postures when no mode is chosen.
FREE_MODE = "squat-and-bend"
#: The rule metadata that names the mode computing a reaching alternative's posture.
POSTURE_KEY = "posture"

#: A seed posture: (name, knee flexion [rad], torso flexion [rad]).
Seed = tuple[str, float, float]
#: A stage of the search: a seed, whether the head's clearance is kept, the held joints.
Stage = tuple[str, float, float, bool, tuple[str, ...]]

#: mode -> (the seeds, what is held).
_MODE_SEEDS: dict[str, tuple[tuple[Seed, ...], tuple[str, ...]]] = {
    "stretch": ((STANDING_SEED,), ()),
    "bend": ((LOW_SEEDS[0],), ("knees",)),
    "squat": ((DEEP_SQUAT_SEED, ("squat", 1.2, 0.1)), ("torso",)),
    "squat-and-bend": (LOW_SEEDS, ()),
}


def pivot_of(mode: str | None, hand: str) -> str:
    """The pivot the hand's goal moves about in ``mode``: the shoulder when stretching, else
    the toes (the whole body, feet fixed).
    """
    return f"{hand.split('_')[0]}_shoulder" if mode == "stretch" else "toes"


def mode_penalties(program: Program, profiles: Sequence[str] = ()) -> dict[str, float]:
    """How much the agent's ``profiles`` raise the comfort cost of each mode of
    :data:`MODES`: for each, the least rise among the rules of ``program`` whose metadata
    names it (``posture = squat``); 0 for a mode no rule names. A negative value is a mode
    the profiles make cheaper. Raises :class:`~posplan.errors.UsageError` for a profile the
    program does not define, or a rule whose ``posture`` names no mode.
    """
    adjusted = apply_profiles(program, tuple(profiles)) if profiles else program
    rises: dict[str, list[float]] = {}
    # apply_profiles keeps the clauses in their order: the two programs pair up.
    for declared, clause in zip(program.clauses, adjusted.clauses, strict=True):
        mode = dict(declared.meta).get(POSTURE_KEY)
        if mode is None:
            continue
        if mode not in MODES:
            raise UsageError(
                f"{declared.origin}: rule `{declared.name}`: `{POSTURE_KEY} = "
                f"{term_text(mode)}` names no mode of the discrete search "
                f"(modes: {', '.join(MODES)})"
            )
        rises.setdefault(str(mode), []).append(clause.comfort - declared.comfort)
    return {mode: min(rises.get(mode, [0.0])) for mode in MODES}


def preferred_stages(penalties: Mapping[str, float]) -> list[Stage]:
    """The held postures (bend, squat) the free search tries first: those ``penalties``
    (:func:`mode_penalties`) raise less than the free mode's, the least raised first, each
    from its mode's first seed and without the head's clearance.
    """
    free = penalties.get(FREE_MODE, 0.0)
    held = [m for m in MODES if _MODE_SEEDS[m][1] and penalties.get(m, 0.0) < free]
    held.sort(key=lambda m: penalties.get(m, 0.0))  # a stable sort: ties in MODES' order
    return [(*_MODE_SEEDS[m][0][0], False, _MODE_SEEDS[m][1]) for m in held]


def stages(
    body: Body,
    goal: np.ndarray,
    penalties: Mapping[str, float] | None = None,
    mode: str | None = None,
) -> list[Stage]:
    """(seed name, knee [rad], torso [rad], head guarded, held joints) in the order the
    search tries them: each seed first without the head's clearance, then with it, the most
    lowered first (the positioner keeps the head out while it squats and bends, figure 6).
    Where the search is free (no ``mode``, or :data:`FREE_MODE`), the held postures the
    profiles' ``penalties`` prefer come before all of them (:func:`preferred_stages`).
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
    if mode in (None, FREE_MODE):
        out[:0] = preferred_stages(penalties or {})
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
