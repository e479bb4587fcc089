"""The final approach of a reach that ends in a grasp (paper §3.2: the hand gets to "the goal
position" collision-free, and the grasp touches its object; §3.1: execution runs each motion
of the chart over its interval).

A reach's goal is the object's grasp point (its centre, DESIGN.md §9), inside the object; a
hand that went straight there from wherever it started would sweep through the object on
its way. A grasp planner's reach does not: it goes first to a *pre-grasp* point standing off
the object along an approach direction, with the hand as it will grasp, and then moves
straight in along that direction. :func:`plan_approach` chooses that direction and the
stand-off:

- the candidate directions are the outward normal of the object's face the hand comes to
  (the face whose normal is nearest the direction from the grasp point toward the hand),
  then, nearest that direction first, the direction itself, eight level ones (its level
  part turned about the vertical by multiples of 45°), straight up and the object's other
  faces; none comes from below (the direction toward the hand is projected onto the
  horizontal when it points down): the support, or the floor, is there;
- the pre-grasp point lies along the direction, beyond the object's surface by the object's
  largest extent kept within :data:`STANDOFF_RANGE` (6 to 10 cm: a bigger object, a wider
  open hand);
- the hand's way in, from the pre-grasp point to where the palm's capsule touches the
  object's surface, must keep :data:`CLEAR` beyond the hand's radius from every other part
  of the scene and from the floor: the first candidate that does is the approach; when
  none does (a board above, a wall behind, a corner), the clearest one.

:class:`Approach` says where the hand is along that way at each share of the reach's
interval: to the pre-grasp point over the first ``1 − share`` of it, and straight in over
the last ``share`` (:data:`APPROACH_SHARE`), each leg with its own minimum-jerk profile
(:mod:`posplan.motion.profiles`: at rest at the pre-grasp point, so the hand turns the corner
without a jerk). Lengths are metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posplan.world.collision import SceneGeometry
from posplan.world.grasp import exit_distance
from posplan.world.scene import SceneObject

#: The least and the most [m] the pre-grasp point stands off the object's surface: the
#: object's largest extent, within these.
STANDOFF_RANGE = (0.06, 0.10)
#: The share of the reach's interval the straight way in takes (the last part of it).
APPROACH_SHARE = 0.35
#: How much room [m] beyond the hand's radius the way in must keep from the scene.
CLEAR = 0.005
#: The turns [deg] about the vertical of the level direction toward the hand that are
#: candidates.
TURNS = (0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0)
#: How many points along the way in (from the pre-grasp point to where the palm's capsule
#: touches the object) are checked.
SAMPLES = 9
#: Two candidate directions closer than this [rad] are one.
SAME_DIRECTION = np.radians(10.0)

_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Approach:
    """The final approach to the grasp point ``grasp`` [m]: from the pre-grasp point
    ``grasp + standoff · normal`` straight in along ``−normal`` (``normal`` a unit vector
    out of the object), over the last ``share`` of the reach's interval. ``clearance`` is
    the least room [m] the way in leaves beyond the hand's radius (negative: even the
    clearest candidate touches the scene).
    """

    grasp: tuple[float, float, float]
    normal: tuple[float, float, float]
    standoff: float
    share: float = APPROACH_SHARE
    clearance: float = 0.0

    @property
    def pregrasp(self) -> np.ndarray:
        """The pre-grasp point [m], where the straight way in begins."""
        return np.asarray(self.grasp) + self.standoff * np.asarray(self.normal)

    def split(self, start: float, end: float) -> float:
        """When [s] the straight way in begins, for a reach over [``start``, ``end``]."""
        return end - self.share * (end - start)


def plan_approach(
    geometry: SceneGeometry,
    obj: SceneObject,
    grasp: np.ndarray,
    hand: np.ndarray,
    radius: float,
    share: float = APPROACH_SHARE,
) -> Approach:
    """The approach of a hand of capsule ``radius`` [m], now at ``hand`` [m], to the grasp
    point ``grasp`` [m] of the object ``obj`` in the scene of ``geometry`` (module
    docstring).
    """
    grasp = np.asarray(grasp, dtype=float)
    others = [o.name for o in geometry.scene.objects if o.name != obj.name]
    room = _room_field(geometry, [obj.name], bool(others))
    extent = float(np.max(obj.bounds[1] - obj.bounds[0]))
    gap = float(np.clip(extent, *STANDOFF_RANGE))
    best: Approach | None = None
    for n in approach_normals(obj, grasp, np.asarray(hand, dtype=float)):
        surface = exit_distance(geometry.scene, obj.name, grasp, n)
        standoff = surface + gap
        way = grasp + np.linspace(surface + radius, standoff, SAMPLES)[:, None] * n
        clearance = float(np.min(room(way))) - radius
        found = Approach(_triple(grasp), _triple(n), float(standoff), share, clearance)
        if clearance >= CLEAR:
            return found
        if best is None or clearance > best.clearance:
            best = found
    assert best is not None  # approach_normals gives at least straight up
    return best


def approach_normals(obj: SceneObject, grasp: np.ndarray, hand: np.ndarray) -> list[np.ndarray]:
    """The candidate approach directions (unit vectors out of the object), best first: the
    outward normal of the face of ``obj`` the hand at ``hand`` [m] comes to; then, nearest
    the direction from ``grasp`` [m] toward the hand first (projected onto the horizontal
    when it points down), that direction, its level part turned about the vertical by
    :data:`TURNS`, straight up and the object's other faces; none points down.
    """
    toward = np.asarray(hand, dtype=float) - np.asarray(grasp, dtype=float)
    if toward[2] < 0.0:
        toward[2] = 0.0
    toward = _unit(toward)
    faces = [f for f in face_normals(obj, toward) if f[2] > -1e-9]
    first = max(faces, key=lambda f: float(f @ toward)) if faces else toward
    level = np.array([toward[0], toward[1], 0.0])
    level = level / np.linalg.norm(level) if np.linalg.norm(level) > 1e-9 else np.array([1.0, 0, 0])
    turned = [_turn(level, np.radians(a)) for a in TURNS]
    rest = sorted([toward, *turned, _UP, *faces], key=lambda n: -float(_unit(n) @ toward))
    out: list[np.ndarray] = []
    for n in [first, *rest]:
        n = _unit(n)
        if n[2] < -1e-9:
            continue
        if all(np.arccos(np.clip(n @ m, -1.0, 1.0)) > SAME_DIRECTION for m in out):
            out.append(n)
    return out


def face_normals(obj: SceneObject, toward: np.ndarray) -> list[np.ndarray]:
    """The outward face normals of ``obj``'s largest part: a box's six, a cylinder's two
    caps and the side's normal nearest the unit ``toward``; ``toward`` itself for a sphere
    or a mesh.
    """
    part = max(obj.parts, key=lambda p: p.box_volume)
    R = part.pose[:3, :3]
    if part.kind == "box":
        return [s * R[:, k] for k in range(3) for s in (1.0, -1.0)]
    if part.kind == "cylinder":
        axis = R[:, 2]
        side = toward - (toward @ axis) * axis
        caps = [axis, -axis]
        return caps + [side / np.linalg.norm(side)] if np.linalg.norm(side) > 1e-9 else caps
    return [toward]


def _room_field(geometry: SceneGeometry, ignore: list[str], scene: bool):
    """World points (n, 3) [m] → their distance [m] to the nearest scene part not in
    ``ignore`` (``scene`` False: there is none), or to the floor when that is nearer.
    """
    distance = geometry.point_distance_field(ignore=ignore, cutoff=1.0) if scene else None

    def room(points: np.ndarray) -> np.ndarray:
        floor = points[:, 2]
        if distance is None:
            return floor
        d, _ = distance(points)
        return np.minimum(d, floor)

    return room


def _turn(v: np.ndarray, angle: float) -> np.ndarray:
    """``v`` turned by ``angle`` [rad] about the vertical."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return _UP.copy() if n < 1e-9 else np.asarray(v, dtype=float) / n


def _triple(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
