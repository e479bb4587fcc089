"""The joint-space path planner execution falls back on (paper §3.2: "we can use a
full-fledged robot motion planner, e.g., a path planner (Ching 1991) that finds a sequence of
postures that satisfy ... collision avoidance constraints"; "dropping down to the joint space
formulation occurs only when further planning using the task space measurements is no longer
feasible").

:func:`plan_joint_path` searches the box ``lower ≤ x ≤ upper`` of the active chain's
parameters [rad] between a start and a goal configuration with RRT-Connect (Kuffner &
LaValle 2000): two trees, rooted at the start and at the goal, each in turn extended by one
step of at most ``step`` (Euclidean) toward a uniform random sample, the other then greedily
connected toward the new node until it reaches it or is trapped. A new node is accepted when
``is_free`` holds at it and at every point of the edge to it, the edge checked at
``resolution`` in the max-norm (no parameter moves more than that between two checks), its
midpoints first. The path found is shortened by random shortcuts (two waypoints joined
straight when that edge is free, at most ``shortcuts`` tries) and returned as its corner
waypoints only: every straight edge between consecutive waypoints is free at that resolution.

Contract. Bad input (shapes, non-finite numbers, a start or goal outside the limits, a
non-positive budget) raises :class:`JointPathError`; a start or goal in collision raises its
subclass :class:`EndInCollision`, naming the end. "No path within the budgets" (``max_samples``
tree nodes, ``max_seconds`` of wall time) returns ``None``. The time budget covers the
smoothing too: a path found late is returned with fewer shortcuts. For a given seed the answer
is the same every run, unless the time budget cut the search or the smoothing short.

:func:`posture_checker` builds ``is_free`` for the figure: the body in ``base_q`` with the
active parameters set to ``x`` is free when every capsule (the fingers left out unless named)
keeps ``margin`` [m] from the scene's capsule field (:mod:`posplan.solvers.body_clearance`).
:func:`posture_clearance` gives that least clearance itself. Only the joints the active
parameters move are recomputed; a capsule they do not move is checked once, at the start.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from posplan.body import Body
from posplan.body.geometry import Capsule
from posplan.body.kinematics import NUMPY, Pose, ancestor_dofs, walk
from posplan.errors import PosplanError
from posplan.solvers.body_clearance import call_capsule_field, clearance_capsules
from posplan.solvers.goals import BodyClearance, CapsuleField

__all__ = [
    "SHORTCUTS",
    "EndInCollision",
    "JointPath",
    "JointPathError",
    "plan_joint_path",
    "posture_checker",
    "posture_clearance",
]

#: How many random shortcuts the smoothing tries by default.
SHORTCUTS = 64
#: How far [rad] a start or goal may lie outside the limits and still count as within them
#: (a posture solved onto a limit, rounded).
LIMIT_SLACK = 1e-9


class JointPathError(PosplanError):
    """A joint-space path problem that cannot be posed: bad shapes, numbers or budgets."""


class EndInCollision(JointPathError):
    """The start or the goal configuration (``end``, its values ``x``) is not free."""

    def __init__(self, end: str, x: np.ndarray) -> None:
        super().__init__(f"the {end} configuration is in collision")
        self.end = end
        self.x = x


@dataclass(frozen=True)
class JointPath:
    """A collision-free path of the active parameters: ``waypoints`` (k, n) [rad], start
    first, goal last, each straight edge between consecutive waypoints free at the planner's
    resolution (read-only); ``samples`` tree nodes added, ``checks`` calls of ``is_free``,
    ``seconds`` of wall time, smoothing included.
    """

    waypoints: np.ndarray
    samples: int
    checks: int
    seconds: float


def plan_joint_path(
    start: np.ndarray,
    goal: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    is_free: Callable[[np.ndarray], bool],
    *,
    seed: int = 0,
    step: float = 0.1,
    max_samples: int = 2000,
    max_seconds: float = 2.0,
    resolution: float = 0.02,
    shortcuts: int = SHORTCUTS,
    sampler: Callable[[np.random.Generator], np.ndarray] | None = None,
) -> JointPath | None:
    """A free path from ``start`` to ``goal`` (n,) [rad] ([m] for a translation parameter)
    within ``lower``–``upper`` by RRT-Connect and shortcut smoothing (module docstring), or
    ``None`` when none was found within ``max_samples`` tree nodes and ``max_seconds`` [s].
    The straight edge is tried first. ``step`` [rad] is the longest extension (Euclidean),
    ``resolution`` [rad] the edge checks' spacing (max-norm), ``shortcuts`` the smoothing's
    tries; ``seed`` seeds the numpy Generator that draws the samples and the shortcuts;
    ``sampler``, when given, draws the samples from that Generator instead of uniformly in
    the box (they are clipped into it).

    Raises :class:`JointPathError` on bad input and :class:`EndInCollision` when the start
    or the goal is not free.
    """
    began = time.perf_counter()
    start, goal, lower, upper = _checked(start, goal, lower, upper)
    _check_budgets(step, max_samples, max_seconds, resolution, shortcuts)
    search = _Search(is_free, resolution)
    for end, x in (("start", start), ("goal", goal)):
        if not search.free(x):
            raise EndInCollision(end, x)
    if search.edge_free(start, goal):
        path = [start, goal]
    else:
        rng = np.random.default_rng(seed)
        draw = sampler or (lambda g: g.uniform(lower, upper))
        found = _rrt_connect(
            search,
            start,
            goal,
            lambda: np.clip(draw(rng), lower, upper),
            step,
            max_samples,
            began + max_seconds,
        )
        if found is None:
            return None
        path = _shortcut(search, found, rng, shortcuts, began + max_seconds)
    waypoints = np.array(path, dtype=float)
    waypoints.setflags(write=False)
    return JointPath(waypoints, search.samples, search.checks, time.perf_counter() - began)


def _checked(
    start: np.ndarray, goal: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The four vectors as float arrays of one shape (n,), n ≥ 1, finite, ``lower ≤ upper``,
    and the start and goal within the limits (to :data:`LIMIT_SLACK`, and kept exactly as
    given); else :class:`JointPathError`.
    """
    named = {"start": start, "goal": goal, "lower": lower, "upper": upper}
    arrays = {k: np.array(v, dtype=float) for k, v in named.items()}
    n = arrays["start"].shape
    if len(n) != 1 or n[0] == 0:
        raise JointPathError(f"start: expected a non-empty vector, got shape {n}")
    for k, v in arrays.items():
        if v.shape != n:
            raise JointPathError(f"{k}: expected shape {n} like the start, got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise JointPathError(f"{k}: non-finite values")
    lo, hi = arrays["lower"], arrays["upper"]
    if np.any(lo > hi):
        i = int(np.argmax(lo > hi))
        raise JointPathError(f"limits of parameter {i}: lower {lo[i]:.4f} > upper {hi[i]:.4f}")
    for k in ("start", "goal"):
        v = arrays[k]
        out = (v < lo - LIMIT_SLACK) | (v > hi + LIMIT_SLACK)
        if np.any(out):
            i = int(np.argmax(out))
            raise JointPathError(
                f"{k}: parameter {i} is {v[i]:.4f} rad, outside [{lo[i]:.4f}, {hi[i]:.4f}]"
            )
    return arrays["start"], arrays["goal"], lo, hi


def _check_budgets(
    step: float, max_samples: int, max_seconds: float, resolution: float, shortcuts: int
) -> None:
    for name, value in (("step", step), ("max_seconds", max_seconds), ("resolution", resolution)):
        if not (math.isfinite(value) and value > 0.0):
            raise JointPathError(f"{name}: expected a positive number, got {value!r}")
    for name, count in (("max_samples", max_samples), ("shortcuts", shortcuts)):
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise JointPathError(f"{name}: expected a whole number >= 0, got {count!r}")


@lru_cache(maxsize=256)
def _bisection(m: int) -> tuple[int, ...]:
    """The interior indices 1 … m−1 of an edge cut in m pieces, coarse to fine (the middle
    first, then the quarters' middles, ...), so that an edge through an obstacle fails early.
    """
    order: list[int] = []
    spans = deque([(0, m)])
    while spans:
        lo, hi = spans.popleft()
        if hi - lo > 1:
            mid = (lo + hi) // 2
            order.append(mid)
            spans.extend(((lo, mid), (mid, hi)))
    return tuple(order)


class _Search:
    """``is_free`` counted, an edge test at ``resolution`` (max-norm), and the node count."""

    def __init__(self, is_free: Callable[[np.ndarray], bool], resolution: float) -> None:
        self.is_free, self.resolution = is_free, resolution
        self.checks = self.samples = 0

    def free(self, x: np.ndarray) -> bool:
        self.checks += 1
        return bool(self.is_free(x))

    def edge_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether every check point strictly between ``a`` and ``b`` is free (both ends are
        known free): ⌈‖b − a‖∞ / resolution⌉ pieces.
        """
        m = math.ceil(float(np.max(np.abs(b - a))) / self.resolution)
        if m <= 1:
            return True
        d = b - a
        return all(self.free(a + d * (k / m)) for k in _bisection(m))


class _Tree:
    """Nodes (preallocated) and each node's parent index (−1 at the root)."""

    def __init__(self, root: np.ndarray, capacity: int) -> None:
        self.nodes = np.empty((capacity + 1, len(root)))
        self.parent = np.full(capacity + 1, -1, dtype=int)
        self.nodes[0], self.count = root, 1

    def nearest(self, x: np.ndarray) -> int:
        d = self.nodes[: self.count] - x
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))

    def add(self, x: np.ndarray, parent: int) -> int:
        self.nodes[self.count], self.parent[self.count] = x, parent
        self.count += 1
        return self.count - 1

    def branch(self, i: int) -> list[np.ndarray]:
        """The nodes from node ``i`` back to the root."""
        out = []
        while i >= 0:
            out.append(self.nodes[i].copy())
            i = int(self.parent[i])
        return out


_TRAPPED, _ADVANCED, _REACHED = 0, 1, 2


def _extend(search: _Search, tree: _Tree, target: np.ndarray, step: float) -> tuple[int, int]:
    """One step of ``tree`` toward ``target``: its status and the new node's index (−1)."""
    near = tree.nearest(target)
    a = tree.nodes[near]
    d = target - a
    dist = float(np.sqrt(d @ d))
    if dist <= step:
        x, status = target.copy(), _REACHED
    else:
        x, status = a + d * (step / dist), _ADVANCED
    if not (search.free(x) and search.edge_free(a, x)):
        return _TRAPPED, -1
    search.samples += 1
    return status, tree.add(x, near)


def _rrt_connect(
    search: _Search,
    start: np.ndarray,
    goal: np.ndarray,
    draw: Callable[[], np.ndarray],
    step: float,
    max_samples: int,
    deadline: float,
) -> list[np.ndarray] | None:
    """The raw RRT-Connect path from ``start`` to ``goal`` (its tree nodes), or ``None``."""
    a, b = _Tree(start, max_samples), _Tree(goal, max_samples)
    a_from_start, last = True, -1
    while search.samples < max_samples and time.perf_counter() < deadline:
        status, new = _extend(search, a, draw(), step)
        if status != _TRAPPED:
            target = a.nodes[new]
            status = _ADVANCED
            while (
                status == _ADVANCED
                and search.samples < max_samples
                and time.perf_counter() < deadline
            ):
                status, last = _extend(search, b, target, step)
            if status == _REACHED:
                # b's last node is a's new one: root of a … new, then b's branch to its root.
                path = a.branch(new)[::-1] + b.branch(last)[1:]
                if not a_from_start:
                    path.reverse()
                path[0], path[-1] = start.copy(), goal.copy()
                return path
        a, b, a_from_start = b, a, not a_from_start
    return None


def _shortcut(
    search: _Search,
    path: list[np.ndarray],
    rng: np.random.Generator,
    tries: int,
    deadline: float,
) -> list[np.ndarray]:
    """``path`` with random shortcuts taken: ``tries`` times (fewer when the path is down to
    one edge or the ``deadline`` has passed), two waypoints at least two apart are drawn and
    the ones between them dropped when the straight edge is free.
    """
    path = list(path)
    for _ in range(tries):
        if len(path) <= 2 or time.perf_counter() >= deadline:
            break
        i = int(rng.integers(0, len(path) - 2))
        j = int(rng.integers(i + 2, len(path)))
        if search.edge_free(path[i], path[j]):
            del path[i + 1 : j]
    return path


def posture_checker(
    body: Body,
    base_q: np.ndarray,
    active: Sequence[int],
    field: CapsuleField,
    margin: float = 0.0,
    segments: Sequence[str] = (),
) -> Callable[[np.ndarray], bool]:
    """``is_free`` for :func:`plan_joint_path` over the parameters ``active`` (indices into
    ``body.params``) of the figure in ``base_q``: ``is_free(x)`` holds when, with
    ``q[active] = x``, every capsule (those named in ``segments``, else all but the
    fingers', :func:`~posplan.solvers.body_clearance.clearance_capsules`) is at least
    ``margin`` [m] from the scene by ``field`` (build it with
    :func:`~posplan.solvers.body_clearance.scene_capsule_field`; keep ``margin`` below its
    cut-off). Raises :class:`JointPathError` on a bad posture, index or segment name.
    """
    if not math.isfinite(margin):
        raise JointPathError(f"margin: expected a finite distance [m], got {margin!r}")
    least = posture_clearance(body, base_q, active, field, segments)
    return lambda x: least(x) >= margin


def posture_clearance(
    body: Body,
    base_q: np.ndarray,
    active: Sequence[int],
    field: CapsuleField,
    segments: Sequence[str] = (),
) -> Callable[[np.ndarray], float]:
    """The least clearance [m] from the scene (at most the field's cut-off) of the capsules
    :func:`posture_checker` checks, as a function of the ``active`` parameters ``x`` (the
    rest as in ``base_q``). Raises :class:`JointPathError` on a bad posture, index or
    segment name.
    """
    q0 = np.array(base_q, dtype=float)
    if q0.shape != (len(body.params),) or not np.all(np.isfinite(q0)):
        raise JointPathError(f"base_q: expected {len(body.params)} finite posture parameters")
    idx = [int(i) for i in active]
    if not idx or len(set(idx)) != len(idx) or not all(0 <= i < len(q0) for i in idx):
        raise JointPathError(f"active: expected distinct parameter indices, got {list(active)}")
    clearance = BodyClearance("joint path", field, margin=0.0, segments=tuple(segments))
    caps = clearance_capsules(body, clearance)
    unknown = sorted(set(segments) - {k.name for k in caps})
    if unknown:
        raise JointPathError(f"segments: no capsule named {', '.join(map(repr, unknown))}")
    count = max(body.body_joints, 1 + max(k.joint for k in caps))
    moved_dofs = np.any(body.coupling[:, idx] != 0.0, axis=1)
    moved = [bool(np.any(moved_dofs[d])) for d in ancestor_dofs(body)[:count]]
    base = Pose(body, q0, hands=count > body.body_joints)
    known = {j: (base.rotations[j], base.positions[j]) for j in range(count) if not moved[j]}
    joints = tuple(j for j in range(count) if moved[j])
    still = [k for k in caps if not moved[k.joint]]
    fixed = math.inf  # the least clearance of the capsules the chain cannot move
    if still:
        d, _, _ = call_capsule_field(
            clearance, *_capsule_arrays(still, base), [k.name for k in still]
        )
        fixed = float(np.min(d))
    caps = [k for k in caps if moved[k.joint]]
    if not caps:
        return lambda x: fixed
    which = np.array([k.joint for k in caps])
    a_off = np.array([k.a for k in caps], dtype=float)
    b_off = np.array([k.b for k in caps], dtype=float)
    radii = np.array([k.radius for k in caps])
    names = [k.name for k in caps]

    def least(x: np.ndarray) -> float:
        q = q0.copy()
        q[idx] = x
        frames, _ = walk(body, body.coupling @ q, NUMPY, joints, known)
        rot = np.array([frames[j][0] for j in which])
        pos = np.array([frames[j][1] for j in which])
        A = pos + np.einsum("kij,kj->ki", rot, a_off)
        B = pos + np.einsum("kij,kj->ki", rot, b_off)
        d, _, _ = call_capsule_field(clearance, A, B, radii, names)
        return min(fixed, float(np.min(d)))

    return least


def _capsule_arrays(
    caps: Sequence[Capsule], pose: Pose
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The capsules' ends (k, 3) [m] at ``pose`` and their radii (k,) [m]."""
    A = np.array([pose.local_point(k.joint, k.a) for k in caps])
    B = np.array([pose.local_point(k.joint, k.b) for k in caps])
    return A, B, np.array([k.radius for k in caps])
