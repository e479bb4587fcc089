"""The whole body's clearance from the scene as constraint rows (paper §3.2: "dropping down
to joint space ... when further planning using the task space measurements is no longer
feasible", the positioner with every capsule's clearance as a constraint).

A :class:`~posplan.solvers.goals.BodyClearance` asks every capsule of the figure
(:func:`~posplan.body.geometry.capsules`, the fingers left out unless named) to keep at least
its margin from the scene. Each capsule is one one-sided row

    g_k = margin − d_k(q) ≤ 0,   ∂g_k/∂q = −∇d_k · ∂p_k/∂q,

with d_k the signed distance [m] of capsule k to its nearest scene part, ∇d_k its gradient
with respect to the capsule's nearest axis point p_k, and ∂p_k/∂q the Jacobian of p_k held
fixed in the capsule's joint frame. That is exact where the nearest pair is unique: moving the
capsule rigidly, the nearest point's slide along the axis changes d only to second order (the
envelope theorem; :mod:`posplan.world.distance`). A capsule farther than the field's cut-off
from everything has d = cut-off and a zero row, so the number of rows is fixed by the
capsules alone (one per capsule), as a compiled NLP needs.

:func:`scene_capsule_field` binds a scene's
:meth:`~posplan.world.collision.SceneGeometry.clearance` to a cut-off and a grasp contact
(:mod:`posplan.world.grasp`): the grasping hand may touch the object and the surface under
it, every other capsule may not. Lengths are metres.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from posplan.body import Body
from posplan.body.geometry import Capsule, capsules
from posplan.solvers.goals import BodyClearance, CapsuleField, ProblemError
from posplan.world.broadphase import NearbyPairs

if TYPE_CHECKING:
    from posplan.solvers.active_kinematics import ActiveKinematics
    from posplan.world.collision import SceneGeometry
    from posplan.world.grasp import GraspContact

__all__ = [
    "CUTOFF",
    "CapsuleSet",
    "call_capsule_field",
    "capsule_set",
    "clearance_capsules",
    "clearance_rows",
    "clearance_shortfall",
    "scene_capsule_field",
]


class LocalPoints(Protocol):
    """What :func:`clearance_shortfall` reads of a posture: a point fixed in a joint's frame."""

    def local_point(self, joint: int, offset: np.ndarray) -> np.ndarray: ...


#: How far [m] the scene's capsule field looks for parts: a capsule farther than this from
#: everything is clear, and its row is inactive.
CUTOFF = 0.1


def clearance_capsules(body: Body, c: BodyClearance) -> tuple[Capsule, ...]:
    """The capsules ``c`` keeps clear: those named in ``c.segments`` (in the figure's
    order), or every capsule but the fingers' (which the positioners leave out) when it
    names none.
    """
    caps = [k for k in capsules(body) if k.joint < body.body_joints]
    if c.segments:
        wanted = set(c.segments)
        return tuple(k for k in caps if k.name in wanted)
    return tuple(caps)


class CapsuleSet(NamedTuple):
    """The capsules a :class:`BodyClearance` keeps clear, as arrays: each one's joint (k,),
    axis ends ``a`` and ``b`` in that joint's frame (k, 3) [m], radius (k,) [m] and name.
    """

    joints: np.ndarray
    a: np.ndarray
    b: np.ndarray
    radius: np.ndarray
    names: list[str]


def capsule_set(body: Body, c: BodyClearance) -> CapsuleSet:
    """:func:`clearance_capsules` of ``c`` as a :class:`CapsuleSet`, kept per body."""
    cache: dict = body.__dict__.setdefault("_capsule_sets", {})
    found = cache.get(c.segments)
    if found is None:
        caps = clearance_capsules(body, c)
        found = cache[c.segments] = CapsuleSet(
            np.array([k.joint for k in caps], dtype=int),
            np.array([k.a for k in caps], dtype=float).reshape(-1, 3),
            np.array([k.b for k in caps], dtype=float).reshape(-1, 3),
            np.array([k.radius for k in caps], dtype=float),
            [k.name for k in caps],
        )
    return found


def scene_capsule_field(
    geometry: SceneGeometry,
    contact: GraspContact | None = None,
    cutoff: float = CUTOFF,
    ignore: Iterable[str] = (),
) -> CapsuleField:
    """The scene's distance to capsules for a :class:`BodyClearance`: the nearest part's
    signed distance per capsule (``cutoff`` [m] where none is nearer), less the grasp
    ``contact``'s exemptions and the parts named in ``ignore``.
    """
    skip = geometry.ignored(ignore)  # an unknown name is reported now, not mid-solve
    near = NearbyPairs(geometry.tree)  # the capsules move little from one call to the next

    def field(
        A: np.ndarray, B: np.ndarray, r: np.ndarray, names: Sequence[str]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        named = list(names) if contact is not None else None
        out = geometry.clearance(A, B, r, cutoff, skip, contact, named, near)
        return out.distance, out.gradient, out.point

    return field


def call_capsule_field(
    c: BodyClearance, A: np.ndarray, B: np.ndarray, r: np.ndarray, names: Sequence[str]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``c.field``'s distances (n,), gradients (n, 3) and axis points (n, 3), checked: a
    field that raises or answers in the wrong shape or with non-finite numbers is named.
    """
    try:
        d, grad, point = c.field(A, B, r, names)
        d, grad = np.asarray(d, dtype=float), np.asarray(grad, dtype=float)
        point = np.asarray(point, dtype=float)
    except Exception as exc:  # the field may be the user's code: name it, whatever it raised
        raise ProblemError(
            f"constraint {c.name!r}: the capsule field raised {type(exc).__name__}: {exc}"
        ) from exc
    n = len(A)
    if d.shape != (n,) or grad.shape != (n, 3) or point.shape != (n, 3):
        raise ProblemError(
            f"constraint {c.name!r}: the capsule field must return distances ({n},), "
            f"gradients ({n}, 3) and points ({n}, 3), got {d.shape}, {grad.shape} and "
            f"{point.shape}"
        )
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(grad)) and np.all(np.isfinite(point))):
        raise ProblemError(f"constraint {c.name!r}: the capsule field returned non-finite numbers")
    return d, grad, point


def clearance_rows(
    c: BodyClearance, caps: CapsuleSet, kin: ActiveKinematics
) -> tuple[np.ndarray, np.ndarray]:
    """The rows g (n,) [m] and their Jacobian G (n × active parameters) at the posture
    ``kin`` last computed (module docstring); a capsule with no part within the cut-off, or
    on a joint no active parameter moves, has a zero Jacobian row.
    """
    A = kin.points(caps.joints, caps.a)
    B = kin.points(caps.joints, caps.b)
    d, grad, point = call_capsule_field(c, A, B, caps.radius, caps.names)
    G = np.zeros((len(caps.joints), len(kin.active)))
    if kin.want_jacobians:
        near = np.flatnonzero(np.any(grad != 0.0, axis=1))
        if len(near):
            G[near] = -kin.gradient_rows(caps.joints[near], point[near], grad[near])
    return c.margin - d, G


def clearance_shortfall(
    c: BodyClearance, body: Body, pose: LocalPoints
) -> tuple[float, str, np.ndarray]:
    """How far [m] the worst capsule is inside ``c``'s margin at ``pose`` (negative: every
    capsule clear by at least that much more), that capsule's name, and every capsule's
    signed distance [m].
    """
    caps = clearance_capsules(body, c)
    A = np.array([pose.local_point(k.joint, np.asarray(k.a)) for k in caps])
    B = np.array([pose.local_point(k.joint, np.asarray(k.b)) for k in caps])
    r = np.array([k.radius for k in caps])
    d, _, _ = call_capsule_field(c, A, B, r, [k.name for k in caps])
    worst = int(np.argmin(d))
    return float(c.margin - d[worst]), caps[worst].name, d
