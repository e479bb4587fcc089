"""What a grasp changes while the motion runs (paper §3.2: the grasping hand touches the
object and the surface it rests on; Table 6's ``carried``: a held object goes where the hand
goes).

From the start of the hand's reach to the object (its last ``move`` before the ``grasp``) until
the object is released, the scene's clearance leaves out the grasp's contact
(:mod:`posplan.world.grasp`); the reach makes a final approach to the object, so that the
palm goes no deeper into it on the way than at the grasp (:mod:`posplan.motion.approach`);
the fingers close over the ``grasp`` and open over the ``release``; from the end of the
grasp the object moves rigidly with the hand.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from posplan.body import Body, Pose
from posplan.body.geometry import capsules, world_capsules
from posplan.motion.approach import Approach, plan_approach
from posplan.motion.executed import Held
from posplan.motion.monitor import Trouble
from posplan.motion.profiles import progress
from posplan.motion.schedule import Motion
from posplan.motion.tracks import LIFT_HEIGHT, grip
from posplan.solvers.body_clearance import CUTOFF, scene_capsule_field
from posplan.solvers.goals import CapsuleField
from posplan.world.environment import Environment
from posplan.world.grasp import GraspContact, grasp_contact

#: How much deeper [m] than at the grasp a reaching palm may go into the object before it.
PALM_DEPTH = 0.004
#: How close [s] one move of a hand must follow another to count as the same reach.
CHAINED = 0.05
#: How much room [m] the lifted object keeps below whatever is over it.
LIFT_ROOM = 0.02

_HAND_JOINTS = {"left_hand": "LeftHand", "right_hand": "RightHand"}


class Holding:
    """The grasps of one execution in the scene of ``env``."""

    def __init__(self, env: Environment) -> None:
        self.env = env
        self._fields: dict[tuple[str, ...] | None, CapsuleField | None] = {}
        self._contacts: dict[tuple[str, str], GraspContact] = {}
        self._inside: dict[str, np.ndarray] = {}
        self._checked: set[int] = set()  # grasps whose reach was checked for depth
        self._attached: dict[tuple[int, str, str], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def grasp_at(self, schedule: Sequence[Motion], t: float) -> tuple[str, str] | None:
        """The (hand, object) whose contact holds at ``t``: from the start of the hand's
        reach before a grasp to the end of its release (or for good).
        """
        g = self.grasp_of(schedule, t)
        return None if g is None else (str(g.part), str(g.obj))

    def grasp_of(self, schedule: Sequence[Motion], t: float) -> Motion | None:
        """The grasp whose contact holds at ``t`` (see :meth:`grasp_at`), or None."""
        for g in schedule:
            if g.primitive != "grasp" or g.obj is None or g.part not in _HAND_JOINTS:
                continue
            begin = _reach_start(schedule, g)
            released = [
                m.end
                for m in schedule
                if m.primitive == "release"
                and m.part == g.part
                and m.obj == g.obj
                and m.start >= g.start
            ]
            end = min(released) if released else float("inf")
            if begin - 1e-9 <= t <= end + 1e-9:
                return g
        return None

    def approach(self, schedule: Sequence[Motion], m: Motion, pose: Pose) -> Approach | None:
        """The final approach of ``m``, the figure being ``pose`` as it starts, when ``m`` is
        a hand's reach to a grasp: the hand's last move before the grasp (none in between),
        ending within :data:`CHAINED` of its start, its goal within the hand's radius of the
        object's box. None for any other motion, and for a hand already at its goal.
        """
        hand = str(m.part)
        if m.primitive != "move" or m.point is None or hand not in _HAND_JOINTS:
            return None
        grasp = next(
            (
                g
                for g in sorted(schedule, key=lambda g: g.start)
                if g.primitive == "grasp" and g.part == hand and g.start >= m.end - CHAINED
            ),
            None,
        )
        found = self.env.object_named(grasp.obj) if grasp and grasp.obj else None
        if grasp is None or found is None:
            return None
        between = [
            o
            for o in schedule
            if o.primitive == "move" and o.part == hand and m.end < o.end <= grasp.start + 1e-9
        ]
        if between or grasp.start > m.end + CHAINED:
            return None
        goal = np.asarray(m.point, dtype=float)
        radius = capsules(pose.body)[self._palm_capsule(pose.body, hand)].radius
        lo, hi = found.bounds
        outside = float(np.linalg.norm(goal - np.clip(goal, lo, hi)))
        if outside > radius or np.linalg.norm(pose.point(hand) - goal) < radius:
            return None
        return plan_approach(self.env.geometry, found, goal, pose.point(hand), radius)

    def field(
        self, schedule: Sequence[Motion], t: float, pose: Pose | None = None
    ) -> CapsuleField | None:
        """The scene's capsule field at ``t``, with the grasp's contact left out (None: the
        scene has no parts). With ``pose``, a palm inside the support (through its edge, not
        on it) loses the support's exemption, as the scene's collision test has it.
        """
        grasp = self.grasp_at(schedule, t)
        if grasp is None or not self.env.scene.parts:
            return self._field(None)
        contact = self._contacts.get(grasp)
        if contact is None:
            contact = self._contacts[grasp] = grasp_contact(
                self.env.scene, self.env.body, grasp[1], grasp[0]
            )
        inside = (
            pose is not None
            and bool(contact.support_parts)
            and self.env.geometry.palm_inside(pose, contact)
        )
        return self._field((*grasp, "inside") if inside else grasp, contact, inside)

    def _field(
        self, key: tuple[str, ...] | None, contact: GraspContact | None = None, inside: bool = False
    ) -> CapsuleField | None:
        if key not in self._fields:
            if not self.env.scene.parts:
                self._fields[key] = None
            else:
                used = contact.without_support() if inside and contact is not None else contact
                self._fields[key] = scene_capsule_field(self.env.geometry, used, cutoff=CUTOFF)
        return self._fields[key]

    def deeper_on_the_way(
        self,
        running: Sequence[Motion],
        schedule: Sequence[Motion],
        pose: Pose,
        poses: Sequence[Pose],
        first: int,
    ) -> Trouble | None:
        """At a grasp's first frame (``pose``), the frame of its reach where the palm was
        deepest in the object, when deeper than now by more than :data:`PALM_DEPTH` (the
        contact lets the hand touch its object, not pass through it on the way), as trouble
        to go back to. ``poses`` are the frames since frame ``first`` (the last cycle's).
        """
        grasp = next((m for m in running if m.primitive == "grasp"), None)
        if grasp is None or grasp.obj is None or grasp.index in self._checked:
            return None
        self._checked.add(grasp.index)
        hand, obj = str(grasp.part), grasp.obj
        now = self.capsule_depth(pose, hand, obj)
        depths = [(self.capsule_depth(p, hand, obj), first + k) for k, p in enumerate(poses)]
        deepest, k = max(depths, default=(0.0, None))
        if k is None or deepest <= now + PALM_DEPTH:
            return None
        # The trouble began at the first frame deeper than allowed, not at the deepest.
        k = next(i for d, i in depths if d > now + PALM_DEPTH)
        reach = [m for m in schedule if m.primitive == "move" and m.part == hand]
        motion = max(reach, key=lambda m: m.end).index if reach else None
        detail = (
            f"the {hand} went {deepest * 1000:.0f} mm into the {obj} on its way, "
            f"{now * 1000:.0f} mm at the grasp"
        )
        return Trouble("collision", hand, motion, detail, back_to=k)

    def capsule_depth(self, pose: Pose, hand: str, obj: str) -> float:
        """How deep [m] the palm's capsule ``hand`` is inside the object ``obj`` (0 outside)."""
        if obj not in self._inside:
            others = [o.name for o in self.env.scene.objects if o.name != obj]
            self._inside[obj] = self.env.geometry.ignored(others)
        index = self._palm_capsule(pose.body, hand)
        A, B, r = world_capsules(pose)
        out = self.env.geometry.clearance(
            A[index : index + 1],
            B[index : index + 1],
            r[index : index + 1],
            0.1,
            self._inside[obj],
        )
        return max(0.0, -float(out.distance[0]))

    @staticmethod
    def _palm_capsule(body: Body, hand: str) -> int:
        return next(k for k, c in enumerate(capsules(body)) if c.name == hand)

    def fingers(
        self, body: Body, q: np.ndarray, schedule: Sequence[Motion], t: float
    ) -> np.ndarray:
        """``q`` with each hand's fingers as the grasps and releases have them at ``t``."""
        out = q
        for side in ("left", "right"):
            closed = 0.0
            for m in schedule:
                if m.part != f"{side}_hand" or m.start > t + 1e-9:
                    continue
                if m.primitive == "grasp":
                    closed = progress(t, m.start, m.end)
                elif m.primitive == "release":
                    closed = min(closed, 1.0 - progress(t, m.start, m.end))
            out = grip(body, out, side, closed)
        return out

    def held(self, pose: Pose, schedule: Sequence[Motion], t: float) -> Held | None:
        """The object a hand carries at ``t`` (from the end of its grasp), and its pose."""
        grasp = self.grasp_of(schedule, t)
        if grasp is None:
            return None
        hand, obj = str(grasp.part), str(grasp.obj)
        key = (grasp.index, hand, obj)  # each grasp attaches the object anew
        if t < grasp.end - 1e-9:
            self._attached.pop(key, None)
            return None
        joint = pose.body.joint_index[_HAND_JOINTS[hand]]
        R, p = pose.rotations[joint], pose.positions[joint]
        if key not in self._attached:
            found = self.env.object_named(obj)
            centre = found.centre if found is not None else pose.point(hand)
            self._attached[key] = (R.T.copy(), R.T @ (np.asarray(centre) - p), np.asarray(centre))
        back, offset, _ = self._attached[key]
        position = p + R @ offset
        return Held(obj, hand, tuple(map(float, position)), _quaternion(R @ back))

    def lift_height(self, m: Motion) -> float:
        """How high [m] a ``lift`` raises its object: :data:`LIFT_HEIGHT`, less when a part
        over the object is nearer than that (the object keeps :data:`LIFT_ROOM` below it).
        """
        if m.primitive != "lift" or m.obj is None:
            return LIFT_HEIGHT
        found = self.env.object_named(m.obj)
        if found is None or not self.env.scene.parts:
            return LIFT_HEIGHT
        lo, hi = found.bounds
        corners = [(x, y) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])]
        columns = np.array([[x, y, hi[2]] for x, y in [*corners, tuple(found.centre[:2])]])
        # What the object rests on is under it, not over it.
        support = grasp_contact(self.env.scene, self.env.body, m.obj, str(m.part)).support
        distance = self.env.geometry.point_distance_field(ignore=[m.obj, *support], cutoff=1.0)
        height = LIFT_HEIGHT
        for h in np.linspace(0.0, LIFT_HEIGHT, 11)[1:]:
            d, _ = distance(columns + np.array([0.0, 0.0, h]))
            if np.any(d < LIFT_ROOM):
                height = max(0.0, h - LIFT_HEIGHT / 10.0)
                break
        return float(height)


def _quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """A rotation matrix as a unit quaternion (w, x, y, z), w ≥ 0."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    return float(w), float(x), float(y), float(z)


def _reach_start(schedule: Sequence[Motion], grasp: Motion) -> float:
    """When the reach to ``grasp`` began [s]: the start of the hand's last move before it,
    or, when replanning stopped that reach and put in the moves that went on from it (each
    replanned move running on from the one before), the start of the move it stopped; the
    grasp's start when no move of the hand comes before it.
    """
    moves = sorted(
        (m for m in schedule if m.primitive == "move" and m.part == grasp.part),
        key=lambda m: m.end,
    )
    before = [m for m in moves if m.start < grasp.start + 1e-9]
    if not before:
        return grasp.start
    chain = [before[-1]]
    for m in reversed(before[:-1]):
        if chain[-1].origin == "replanned" and m.end >= chain[-1].start - CHAINED:
            chain.append(m)
    return min(m.start for m in chain)
