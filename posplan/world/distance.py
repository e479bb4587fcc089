"""Signed distances between capsules and the scene's parts, with gradients (paper §3.2: the
collision-avoiding constraints; DESIGN.md §9).

A capsule is a segment A–B [m] swept by a ball of radius r [m] (the figure's segments,
:func:`posplan.body.geometry.world_capsules`). Its signed distance to a part is

    d = min over t ∈ [0, 1] of s(A + t (B − A)) − r,

where s is the part's signed distance field: positive outside, zero on the surface, minus
the depth inside [m]. Every function here returns, per capsule, ``d`` (n,), the gradient
∇s at the minimising axis point (n, 3) and that axis point p (n, 3). Because p minimises s
along the axis, the derivative of d with respect to any parameter moving the capsule is
∇s(p) · ∂p/∂q with t held fixed (the envelope theorem), so a positioner chains the gradient
through the Jacobian of the point p.

- sphere: the closest point of the segment to the centre, in closed form;
- box (oriented, full extents): exact. In the box's frame s along the segment is, between
  the crossings of the six face planes, either a quadratic in t (outside, the same faces or
  edges or corner nearest throughout) or the largest of six linear functions (inside); the
  minimum is therefore at an end, a crossing, a piece's quadratic minimum or an intersection
  of two of the lines, and all of these candidates are evaluated;
- cylinder (axis z of its frame, centred): s is convex (the cylinder is), hence so is its
  restriction to the segment, and bisection on the sign of its derivative reaches the
  minimiser to the resolution of a double (the rim's exact minimum would need a quartic);
- mesh: exact closest points and the sign of the closest feature's pseudo-normal
  (:mod:`posplan.world.meshdistance`); a component of the mesh that is not closed has no
  inside and its distance is unsigned. Exact for a capsule whose axis stays outside
  (the closest pair of the axis and the faces); an axis that enters the mesh is *sampled*
  for its deepest point, see :func:`capsule_mesh`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from posplan.world.scene import GeometryError

if TYPE_CHECKING:
    import trimesh

    from posplan.world.scene import Part

#: Distance (n,) [m], gradient of s at the axis point (n, 3), the axis point (n, 3) [m].
Distances = tuple[np.ndarray, np.ndarray, np.ndarray]

#: Bisection steps for the cylinder: 2⁻⁴⁸ of a segment is a few fm per metre.
BISECTIONS = 48
#: Longest gap [m] between the axis samples of a capsule against a mesh.
MESH_SPACING = 0.05
#: Most axis samples per capsule against a mesh (a long capsule gets wider gaps).
MESH_SAMPLES = 17
#: Rounds that halve the bracket around the best mesh sample.
MESH_ROUNDS = 5
#: Below this length [m] a vector has no direction: the gradient falls back to a fixed one.
TINY = 1e-12
#: The pairs (k < m) of the six lines ±x_i(t) − half_i whose intersections a box search tries.
_PAIRS = np.triu_indices(6, 1)


def capsule_arrays(A: object, B: object, r: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A``, ``B`` as (n, 3) float arrays and ``r`` as (n,), checked: wrong shapes, negative
    radii or non-finite numbers are named.
    """
    if _checked_already(A, B, r):
        return A, B, r
    A2, B2 = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B))
    if A2.ndim != 2 or A2.shape[1] != 3 or B2.shape != A2.shape:
        raise GeometryError(
            f"capsules: the end points A and B must both be (n, 3), got "
            f"{np.shape(A)} and {np.shape(B)}"
        )
    r1 = np.asarray(r, dtype=float)
    if r1.ndim > 1 or (r1.ndim == 1 and len(r1) != len(A2)):
        raise GeometryError(f"capsules: the radii r must be ({len(A2)},), got {np.shape(r)}")
    r2 = np.broadcast_to(r1, (len(A2),))
    for name, arr in (("A", A2), ("B", B2), ("r", r2)):
        if not np.all(np.isfinite(arr)):
            raise GeometryError(f"capsules: {name} holds non-finite numbers")
    if np.any(r2 < 0):
        raise GeometryError("capsules: a radius r is negative")
    return A2, B2, np.array(r2)


def _checked_already(A: Any, B: Any, r: Any) -> bool:
    """Whether :func:`capsule_arrays` may return ``A``, ``B`` and ``r`` as they are."""
    if not (type(A) is type(B) is type(r) is np.ndarray and A.dtype == B.dtype == r.dtype == float):
        return False
    n = A.shape[0] if A.ndim == 2 else -1
    if A.shape != (n, 3) or B.shape != (n, 3) or r.shape != (n,) or (n and r.min() < 0):
        return False
    with np.errstate(all="ignore"):  # one sum tells finite numbers, or overflows to the check
        return bool(np.isfinite(A.sum() + B.sum() + r.sum()))


# -- frames -------------------------------------------------------------------------------


def _frames(pose: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (n, 3, 3) and origins (n, 3) from one 4 × 4 pose or n of them."""
    pose = np.broadcast_to(np.asarray(pose, dtype=float), (n, 4, 4))
    return pose[:, :3, :3], pose[:, :3, 3]


def _to_local(rot: np.ndarray, origin: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.einsum("nji,nj->ni", rot, x - origin)


def _to_world(rot: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("nij,nj->ni", rot, v)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of ``v`` normalised; rows too short to have a direction become ``fallback``."""
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(norm > TINY, v / np.maximum(norm, TINY), fallback)


# -- sphere -------------------------------------------------------------------------------


def capsule_sphere(A, B, r, centre, radius) -> Distances:
    """Capsules against spheres of ``centre`` (3,) or (n, 3) [m] and ``radius`` [m]."""
    A, B, r = capsule_arrays(A, B, r)
    c = np.broadcast_to(np.asarray(centre, dtype=float), A.shape)
    R = np.broadcast_to(np.asarray(radius, dtype=float), (len(A),))
    d = B - A
    dd = np.einsum("ni,ni->n", d, d)
    t = np.clip(np.einsum("ni,ni->n", c - A, d) / np.where(dd > TINY, dd, 1.0), 0.0, 1.0)
    p = A + t[:, None] * d
    # On the centre any direction is steepest: up is as good as another.
    grad = _unit(p - c, np.array([0.0, 0.0, 1.0]))
    return np.linalg.norm(p - c, axis=1) - R - r, grad, p


# -- box ----------------------------------------------------------------------------------


def box_field(x: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The signed distance [m] of points ``x`` (..., 3) to the box ``|x_i| ≤ half_i`` and
    its gradient: outside, towards the nearest point; inside or on it, the normal of the
    face nearest (the largest |x_i| − half_i).
    """
    q = np.abs(x) - half
    out = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    inside = np.minimum(q.max(axis=-1), 0.0)
    sign = np.where(x < 0, -1.0, 1.0)
    toward = sign * np.maximum(q, 0.0)
    face = np.argmax(q, axis=-1)
    normal = np.zeros_like(x)
    np.put_along_axis(normal, face[..., None], np.take_along_axis(sign, face[..., None], -1), -1)
    outside = (out > 0)[..., None]
    grad = np.where(outside, toward / np.where(outside, out[..., None], 1.0), normal)
    return out + inside, grad


def capsule_box(A, B, r, pose, extents) -> Distances:
    """Capsules against boxes of world transform ``pose`` (4, 4) or (n, 4, 4) and full
    ``extents`` (3,) or (n, 3) [m]; exact (see the module docstring).
    """
    A, B, r = capsule_arrays(A, B, r)
    n = len(A)
    rot, origin = _frames(pose, n)
    half = 0.5 * np.broadcast_to(np.asarray(extents, dtype=float), (n, 3))
    a = _to_local(rot, origin, A)
    d = _to_local(rot, origin, B) - a
    if not np.any(d):  # points (a clearance field's control points): nothing to search
        value, grad = box_field(a, half)
        return value - r, _to_world(rot, grad), A.copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        # Where the segment crosses the planes x_i = ±half_i: the pieces' ends.
        cross = np.concatenate([(half - a) / d, (-half - a) / d], axis=1)
        cross = np.clip(np.where(np.isfinite(cross), cross, 0.0), 0.0, 1.0)
        ends = np.sort(np.concatenate([np.zeros((n, 1)), cross, np.ones((n, 1))], axis=1), 1)
        t0, t1 = ends[:, :-1], ends[:, 1:]
        # Each piece's quadratic: the clamped coordinates stay clamped through it.
        mid = a[:, None] + 0.5 * (t0 + t1)[..., None] * d[:, None]
        held = np.abs(mid) > half[:, None]
        target = np.sign(mid) * half[:, None]
        num = -np.sum(np.where(held, (a[:, None] - target) * d[:, None], 0.0), axis=2)
        den = np.sum(np.where(held, d[:, None] ** 2, 0.0), axis=2)
        quad = np.clip(np.where(den > TINY, num / np.where(den > TINY, den, 1.0), t0), t0, t1)
        # Inside: the six lines ±x_i(t) − half_i, pairwise intersections.
        slope = np.concatenate([d, -d], axis=1)
        icpt = np.concatenate([a - half, -a - half], axis=1)
        k, m = _PAIRS
        meet = (icpt[:, m] - icpt[:, k]) / (slope[:, k] - slope[:, m])
        meet = np.clip(np.where(np.isfinite(meet), meet, 0.0), 0.0, 1.0)
    t = np.concatenate([ends, quad, meet], axis=1)
    s, grads = box_field(a[:, None] + t[..., None] * d[:, None], half[:, None])
    best = np.argmin(s, axis=1)
    tb, value, grad = t[np.arange(n), best], s[np.arange(n), best], grads[np.arange(n), best]
    return value - r, _to_world(rot, grad), A + tb[:, None] * (B - A)


# -- cylinder -----------------------------------------------------------------------------


def cylinder_field(
    x: np.ndarray, radius: np.ndarray, half_height: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The signed distance [m] of points ``x`` (n, 3) to the cylinder ρ ≤ radius, |z| ≤
    half_height (its own frame) and a gradient (a subgradient where s has a crease).
    """
    rho = np.hypot(x[:, 0], x[:, 1])
    u, v = rho - radius, np.abs(x[:, 2]) - half_height
    radial = np.zeros_like(x)
    # On the axis any radial direction is steepest: x is as good as another.
    radial[:, :2] = np.where(
        (rho > TINY)[:, None], x[:, :2] / np.maximum(rho, TINY)[:, None], [1.0, 0.0]
    )
    axial = np.zeros_like(x)
    axial[:, 2] = np.where(x[:, 2] < 0, -1.0, 1.0)
    rim = (u > 0) & (v > 0)
    corner = np.hypot(u, v)
    value = np.where(rim, corner, np.maximum(u, v))
    safe = np.where(rim, corner, 1.0)[:, None]
    grad = np.where(
        rim[:, None],
        (u[:, None] * radial + v[:, None] * axial) / safe,
        np.where((u >= v)[:, None], radial, axial),
    )
    return value, grad


def _cylinder_slope(
    x: np.ndarray, d: np.ndarray, radius: np.ndarray, half: np.ndarray
) -> np.ndarray:
    """ds/dt along direction ``d`` at ``x``, the same (sub)gradient as :func:`cylinder_field`
    on (n,) arrays alone (the bisection's inner loop).
    """
    rho = np.hypot(x[:, 0], x[:, 1])
    u, v = rho - radius, np.abs(x[:, 2]) - half
    rdot = np.where(
        rho > TINY, (x[:, 0] * d[:, 0] + x[:, 1] * d[:, 1]) / np.maximum(rho, TINY), d[:, 0]
    )
    zdot = np.where(x[:, 2] < 0, -d[:, 2], d[:, 2])
    rim = (u > 0) & (v > 0)
    corner = np.where(rim, np.hypot(u, v), 1.0)
    return np.where(rim, (u * rdot + v * zdot) / corner, np.where(u >= v, rdot, zdot))


def capsule_cylinder(A, B, r, pose, radius, height) -> Distances:
    """Capsules against cylinders of world transform ``pose`` (4, 4) or (n, 4, 4), axis along
    the frame's z, centred on its origin, ``radius`` and full ``height`` [m] (scalars or (n,)).
    """
    A, B, r = capsule_arrays(A, B, r)
    n = len(A)
    rot, origin = _frames(pose, n)
    R = np.broadcast_to(np.asarray(radius, dtype=float), (n,))
    h = 0.5 * np.broadcast_to(np.asarray(height, dtype=float), (n,))
    a = _to_local(rot, origin, A)
    d = _to_local(rot, origin, B) - a
    if not np.any(d):  # points (a clearance field's control points): nothing to search
        value, grad = cylinder_field(a, R, h)
        return value - r, _to_world(rot, grad), A.copy()
    lo, hi = np.zeros(n), np.ones(n)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        rising = _cylinder_slope(a + mid[:, None] * d, d, R, h) >= 0.0
        hi, lo = np.where(rising, mid, hi), np.where(rising, lo, mid)
    t = 0.5 * (lo + hi)
    value, grad = cylinder_field(a + t[:, None] * d, R, h)
    return value - r, _to_world(rot, grad), A + t[:, None] * (B - A)


# -- mesh ---------------------------------------------------------------------------------


def mesh_field(mesh: trimesh.Trimesh, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The signed distance [m] of points ``x`` (n, 3) to ``mesh`` (world coordinates) and its
    gradient: exact closest points over the faces a per-mesh tree preselects, the sign from
    the closest feature's angle-weighted pseudo-normal (:mod:`posplan.world.meshdistance`,
    built once per mesh and cached). On the surface the gradient is that pseudo-normal.
    """
    from posplan.world.meshdistance import mesh_field_of

    x = np.asarray(x, dtype=float).reshape(-1, 3)
    if len(x) == 0:
        return np.zeros(0), np.zeros((0, 3))
    value, grad, _ = mesh_field_of(mesh).signed(x)
    return value, grad


def capsule_mesh(A, B, r, mesh: trimesh.Trimesh) -> Distances:
    """Capsules against a triangle mesh in world coordinates [m].

    Exact where the axis keeps outside the mesh: the closest pair of the axis and the
    faces (end points, edges and crossings, :func:`posplan.world.triangles.
    closest_segment_triangles`) gives the axis point p, and s(p) is the minimum. Where p
    lies on the surface or inside a closed component, the deepest axis point may lie
    elsewhere, and those capsules are searched by :func:`_sampled_mesh` as well (the smaller
    value counts).
    """
    from posplan.world.meshdistance import mesh_field_of

    A, B, r = capsule_arrays(A, B, r)
    field = mesh_field_of(mesh)
    if not np.any(B - A):  # points (a clearance field's control points)
        s, g, _ = field.signed(A)
        return s - r, g, A.copy()
    _, t, _ = field.segments(A, B)
    p = A + t[:, None] * (B - A)
    s, g, _ = field.signed(p)
    deep = np.nonzero(s <= TINY)[0]
    if len(deep):
        sd, gd, pd = _sampled_mesh(A[deep], B[deep], mesh)
        better = sd < s[deep]
        k = deep[better]
        s[k], g[k], p[k] = sd[better], gd[better], pd[better]
    return s - r, g, p


def _sampled_mesh(A: np.ndarray, B: np.ndarray, mesh: trimesh.Trimesh) -> Distances:
    """The least s along each axis A–B, searched (for axes that cross or enter the mesh):

    the axis is sampled every :data:`MESH_SPACING` (at most :data:`MESH_SAMPLES` points),
    the bracket around the best sample is halved :data:`MESH_ROUNDS` times (its two
    mid-points tried each round), and finally the axis point nearest the mesh point closest
    to the best one is tried (one step of alternating projection, which makes a capsule
    parallel to a face exact). Every value is the exact distance of an axis point, so the
    result is never below the true distance; it is above it by at most ½ of the final
    bracket where the sampled basin is the right one (always, for a convex mesh), and by at
    most half a sample gap where a narrow feature falls between two samples. Returns s
    (without a radius), its gradient and the axis point.
    """
    n = len(A)
    length = float(np.max(np.linalg.norm(B - A, axis=1), initial=0.0))
    k = 1 if length < TINY else int(min(MESH_SAMPLES, np.ceil(length / MESH_SPACING) + 1))
    ts = np.linspace(0.0, 1.0, k) if k > 1 else np.zeros(1)
    rows = np.arange(n)

    def field(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pts = A[:, None] + t[..., None] * (B - A)[:, None]
        s, g = mesh_field(mesh, pts.reshape(-1, 3))
        return s.reshape(t.shape), g.reshape(*t.shape, 3)

    s, g = field(np.broadcast_to(ts, (n, k)))
    best = np.argmin(s, axis=1)
    tb, sb, gb = ts[best], s[rows, best], g[rows, best]
    step = np.full(n, 1.0 / max(k - 1, 1)) if k > 1 else np.zeros(n)
    for _ in range(MESH_ROUNDS if k > 1 else 0):
        step = 0.5 * step
        trial = np.clip(np.stack([tb - step, tb + step], axis=1), 0.0, 1.0)
        st, gt = field(trial)
        pick = np.argmin(st, axis=1)
        better = st[rows, pick] < sb
        tb = np.where(better, trial[rows, pick], tb)
        sb, gb = np.where(better, st[rows, pick], sb), np.where(better[:, None], gt[rows, pick], gb)
    if k > 1:
        # One step of alternating projection: from the mesh point nearest the best axis
        # point (p − s ∇s) back to the axis.
        p = A + tb[:, None] * (B - A)
        c = p - sb[:, None] * gb
        seg = B - A
        dd = np.einsum("ni,ni->n", seg, seg)
        tp = np.clip(np.einsum("ni,ni->n", c - A, seg) / np.where(dd > TINY, dd, 1.0), 0.0, 1.0)
        sp, gp = field(tp[:, None])
        better = sp[:, 0] < sb
        tb = np.where(better, tp, tb)
        sb, gb = np.where(better, sp[:, 0], sb), np.where(better[:, None], gp[:, 0], gb)
    return sb, gb, A + tb[:, None] * (B - A)


# -- any part -----------------------------------------------------------------------------


def capsule_part(A, B, r, part: Part) -> Distances:
    """Capsules against one scene part, whatever its shape."""
    if part.kind == "box":
        return capsule_box(A, B, r, part.pose, part.size)
    if part.kind == "cylinder":
        return capsule_cylinder(A, B, r, part.pose, part.size[0], part.size[1])
    if part.kind == "sphere":
        return capsule_sphere(A, B, r, part.pose[:3, 3], part.size[0])
    return capsule_mesh(A, B, r, part.world_mesh)


def point_part(points, part: Part) -> tuple[np.ndarray, np.ndarray]:
    """The signed distance [m] of ``points`` (n, 3) to one part, and its gradient (n, 3)."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    d, grad, _ = capsule_part(points, points, np.zeros(len(points)), part)
    return d, grad


__all__ = [
    "Distances",
    "GeometryError",
    "box_field",
    "capsule_arrays",
    "capsule_box",
    "capsule_cylinder",
    "capsule_mesh",
    "capsule_part",
    "capsule_sphere",
    "cylinder_field",
    "mesh_field",
    "point_part",
]
