"""Collision and clearance between the figure and the scene (paper §3.2 and Table 5's
``collision-free``; DESIGN.md §9).

:class:`SceneGeometry` is built once per scene: it keeps the parts' shapes stacked by kind,
their world meshes and an R-tree over their bounding boxes (:mod:`posplan.world.broadphase`).
A query takes the figure's capsules (:func:`posplan.body.geometry.world_capsules`), finds the
parts whose boxes come within the cut-off of each capsule, computes the exact signed
distances of those pairs (:mod:`posplan.world.distance`) and keeps the nearest part per
capsule. From it:

- :meth:`SceneGeometry.clearance`, the signed distance of each capsule to the scene with its
  gradient, for the positioners;
- :meth:`SceneGeometry.collision_free` and :meth:`SceneGeometry.colliding_parts`, the rules'
  ``collision-free`` of a body chain;
- :meth:`SceneGeometry.point_distance_field`, the scene's signed distance field for
  :class:`posplan.solvers.goals.Clearance` (e.g. the head kept out of a table top).

Each query takes an optional grasp ``contact`` (:class:`~posplan.world.grasp.GraspContact`):
the grasping hand's touching of the object it grasps, and of the surface under it within the
hand's thickness, is then not a collision; every other pair still is.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from posplan.body.geometry import capsules, world_capsules
from posplan.errors import close_names
from posplan.world.broadphase import NearbyPairs, PartTree, capsule_boxes
from posplan.world.distance import (
    GeometryError,
    capsule_arrays,
    capsule_box,
    capsule_cylinder,
    capsule_mesh,
    capsule_sphere,
)

if TYPE_CHECKING:
    from posplan.body.kinematics import Pose
    from posplan.world.grasp import GraspContact
    from posplan.world.regions import DistanceField
    from posplan.world.scene import Scene

#: Distances within this of the margin count as touching, not colliding [m].
TOUCH = 1e-9
#: How far beyond the margin [m] ``collision_free`` looks (it needs the sign alone).
LOOK = 0.01


class Contact(NamedTuple):
    """A body segment (its capsule's name) within the margin of a scene part (``object.part``),
    at signed ``distance`` [m] (negative: penetrating by that much).
    """

    segment: str
    part: str
    distance: float


class Clearances(NamedTuple):
    """Per capsule: the signed ``distance`` [m] to the nearest part (the cut-off where none is
    nearer), that ``part``'s index in ``scene.parts`` (−1 for none), the ``gradient`` of the
    distance with respect to the capsule's axis point ``point`` [m] (zero for none).
    """

    distance: np.ndarray
    part: np.ndarray
    gradient: np.ndarray
    point: np.ndarray


class SceneGeometry:
    """The scene's collision geometry, built once per :class:`~posplan.world.scene.Scene`."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.parts = scene.parts
        self.keys = tuple(p.key for p in self.parts)
        self.kinds = np.array([p.kind for p in self.parts], dtype=object)
        self.tree = PartTree(np.array([p.bounds for p in self.parts]).reshape(-1, 2, 3))
        self._poses = np.array([p.pose for p in self.parts], dtype=float).reshape(-1, 4, 4)
        # Each kind's size columns, padded to three (a box's extents, a cylinder's radius
        # and height, a sphere's radius), so a batch of pairs gathers them in one step.
        self._sizes = np.zeros((len(self.parts), 3))
        for i, p in enumerate(self.parts):
            self._sizes[i, : len(p.size)] = p.size
        self._meshes = {i: p.world_mesh for i, p in enumerate(self.parts) if p.kind == "mesh"}

    # -- names ----------------------------------------------------------------------------

    def ignored(self, ignore: Iterable[str] = ()) -> np.ndarray:
        """A mask over ``scene.parts`` of those named in ``ignore``: object names (all their
        parts) or part keys ``object.part``. An unknown name is an error that lists the
        closest known ones.
        """
        return self.scene.part_mask(ignore, "ignore")

    # -- pairs ----------------------------------------------------------------------------

    def pair_distances(
        self,
        A,
        B,
        r,
        cutoff: float,
        ignore: Iterable[str] | np.ndarray = (),
        contact: GraspContact | None = None,
        names: list[str] | None = None,
        near: NearbyPairs | None = None,
    ) -> tuple[np.ndarray, ...]:
        """Every (capsule, part) pair whose boxes come within ``cutoff`` [m]: capsule indices,
        part indices, signed distances [m], gradients and axis points, as arrays. ``ignore``
        is names (see :meth:`ignored`) or already a mask over the parts. With a grasp
        ``contact``, ``names`` gives each capsule's name: the grasping hand's pairs with the
        grasped object are left out, and its pairs with the support near the object count
        as far as their depth exceeds the hand's thickness. ``near`` (on :attr:`tree`) keeps
        the broad phase's candidates from one query of the same capsules to the next.
        """
        return self._pairs(*capsule_arrays(A, B, r), cutoff, ignore, contact, names, near)

    def _pairs(self, A, B, r, cutoff, ignore, contact, names, near) -> tuple[np.ndarray, ...]:
        """:meth:`pair_distances` of capsules :func:`capsule_arrays` has checked."""
        if not (np.isfinite(cutoff) and cutoff >= 0):
            raise GeometryError(f"cutoff: must be a finite distance ≥ 0 [m], got {cutoff!r}")
        if contact is not None and (names is None or len(names) != len(A)):
            raise GeometryError("contact: the capsules' names are needed, one per capsule")
        cap, part = (self.tree if near is None else near).pairs(*capsule_boxes(A, B, r, cutoff))
        skip = ignore if isinstance(ignore, np.ndarray) else self.ignored(ignore)
        keep = ~skip[part]
        cap, part = cap[keep], part[keep]
        if not len(cap):  # nothing within the cut-off: no exact distance to compute
            return cap, part, np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
        d = np.empty(len(cap))
        grad, point = np.empty((len(cap), 3)), np.empty((len(cap), 3))
        kinds = self.kinds[part]
        for kind in ("box", "cylinder", "sphere"):
            sel = np.nonzero(kinds == kind)[0]
            if len(sel) == 0:
                continue
            c, j = cap[sel], part[sel]
            size = self._sizes[j]
            if kind == "box":
                out = capsule_box(A[c], B[c], r[c], self._poses[j], size)
            elif kind == "cylinder":
                out = capsule_cylinder(A[c], B[c], r[c], self._poses[j], size[:, 0], size[:, 1])
            else:
                out = capsule_sphere(A[c], B[c], r[c], self._poses[j, :3, 3], size[:, 0])
            d[sel], grad[sel], point[sel] = out
        for j, mesh in self._meshes.items():
            sel = np.nonzero(part == j)[0]
            if len(sel):
                c = cap[sel]
                d[sel], grad[sel], point[sel] = capsule_mesh(A[c], B[c], r[c], mesh)
        if contact is not None and names is not None and len(cap):
            keep, d = contact.apply(names, cap, part, d, point)
            cap, part, d, grad, point = cap[keep], part[keep], d[keep], grad[keep], point[keep]
        return cap, part, d, grad, point

    # -- queries --------------------------------------------------------------------------

    def clearance(
        self,
        A,
        B,
        r,
        cutoff: float = 0.5,
        ignore: Iterable[str] | np.ndarray = (),
        contact: GraspContact | None = None,
        names: list[str] | None = None,
        near: NearbyPairs | None = None,
    ) -> Clearances:
        """For capsules ``A``–``B`` (n, 3) of radii ``r`` (n,) [m]: the signed distance to the
        nearest part, the part, the gradient with respect to the closest axis point and that
        point. A capsule with no part nearer than ``cutoff`` [m] gets the cut-off, part −1,
        a zero gradient and its end ``A`` as the point. ``contact`` and ``names``: the grasp's
        exemptions, as for :meth:`pair_distances` (the palm guard of
        :meth:`colliding_parts` needs a posture and is not applied here), and so is ``near``.
        """
        A, B, r = capsule_arrays(A, B, r)
        cap, part, d, grad, point = self._pairs(A, B, r, cutoff, ignore, contact, names, near)
        out = Clearances(
            np.full(len(A), float(cutoff)), np.full(len(A), -1), np.zeros((len(A), 3)), A.copy()
        )
        if len(cap):
            order = np.lexsort((d, cap))
            first = order[np.r_[True, cap[order][1:] != cap[order][:-1]]]
            near = first[d[first] < cutoff]
            c = cap[near]
            out.distance[c], out.part[c] = d[near], part[near]
            out.gradient[c], out.point[c] = grad[near], point[near]
        return out

    def _figure(self, pose: Pose, joints: Iterable[int | str] | None):
        A, B, r = world_capsules(pose)
        names = [c.name for c in capsules(pose.body)[: len(A)]]
        if joints is None:
            return A, B, r, names
        body = pose.body
        wanted = set()
        for j in [joints] if isinstance(joints, str | int | np.integer) else joints:
            if isinstance(j, str):
                if j not in body.joint_index:
                    close = close_names(j, body.joint_index, n=3)
                    hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
                    raise GeometryError(f"joints: the figure has no joint {j!r}{hint}")
                j = body.joint_index[j]
            wanted.add(int(j))
        sel = [k for k, c in enumerate(capsules(body)[: len(A)]) if c.joint in wanted]
        return A[sel], B[sel], r[sel], [names[k] for k in sel]

    def colliding_parts(
        self,
        pose: Pose,
        joints: Iterable[int | str] | None = None,
        margin: float = 0.0,
        ignore: Iterable[str] = (),
        contact: GraspContact | None = None,
    ) -> tuple[Contact, ...]:
        """Each (body segment, part) pair nearer than ``margin`` [m], nearest first, for the
        capsules of ``joints`` (indices or names; all of the figure's when None), less the
        grasp ``contact``'s exemptions. When the grasping hand's palm point is itself inside
        a support part (a hand pushed through a board), the support is not exempt.
        """
        if not np.isfinite(margin):
            raise GeometryError(f"margin: must be a finite distance [m], got {margin!r}")
        A, B, r, names = self._figure(pose, joints)
        if contact is not None and contact.support_parts and self.palm_inside(pose, contact):
            contact = contact.without_support()
        cutoff = max(margin, 0.0) + LOOK
        cap, part, d, _, _ = self.pair_distances(A, B, r, cutoff, ignore, contact, names)
        hit = np.nonzero(d < margin - TOUCH)[0]
        hit = hit[np.argsort(d[hit], kind="stable")]
        return tuple(Contact(names[cap[k]], self.keys[part[k]], float(d[k])) for k in hit)

    def collision_free(
        self,
        pose: Pose,
        joints: Iterable[int | str] | None = None,
        margin: float = 0.0,
        ignore: Iterable[str] = (),
        contact: GraspContact | None = None,
    ) -> bool:
        """Whether every capsule of ``joints`` (all of the figure's when None) keeps at least
        ``margin`` [m] from every part not in ``ignore`` (touching, at margin 0, is free),
        less the grasp ``contact``'s exemptions.
        """
        return not self.colliding_parts(pose, joints, margin, ignore, contact)

    def palm_inside(self, pose: Pose, contact: GraspContact) -> bool:
        """Whether the grasping hand's palm point [m] lies inside a support part."""
        p = pose.point(contact.hand).reshape(1, 3)
        _, part, d, _, _ = self.pair_distances(p, p, np.zeros(1), LOOK)
        return bool(np.any((d < 0.0) & np.isin(part, list(contact.support_parts))))

    def point_distance_field(
        self, ignore: Iterable[str] = (), cutoff: float = 1.0
    ) -> DistanceField:
        """The scene's signed distance field for :class:`~posplan.solvers.goals.Clearance`:
        world points (n, 3) [m] → distances (n,) [m] (positive outside every part, capped at
        ``cutoff``) and their gradients (n, 3) (zero beyond the cut-off). The parts named in
        ``ignore`` are left out (e.g. the object the hand is to grasp).
        """
        skip = self.ignored(ignore)  # an unknown name is reported now, not at the first solve

        def distance(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            pts = np.asarray(points, dtype=float).reshape(-1, 3)
            out = self.clearance(pts, pts, np.zeros(len(pts)), cutoff, skip)
            return out.distance, out.gradient

        return distance


__all__ = ["Clearances", "Contact", "SceneGeometry"]
