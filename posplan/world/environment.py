"""What the spatial relations look at (paper Table 5, §3.2; DESIGN.md §9): the scene, the
agent's figure and its current posture.

An :class:`Environment` is given to the planner's world
(``SimulatedWorld(environment=...)``); the relations of :mod:`posplan.world.relations` reach
it as ``world.environment``, with the figure where the plan has put it
(:func:`posplan.world.planned.environment_of`). The posture
``q`` is the figure's posture parameters, its root at the agent's ground position and facing
(``Hips.x``, ``Hips.y`` [m], ``Hips.yaw`` [rad]). The scene's collision geometry is built on
first use and shared by every environment :meth:`Environment.moved` derives, since the scene
does not change when the figure moves.

The relations are registered with the plug-in registry by whoever plans with an environment
(:func:`posplan.solvers.placing_relations.register_placing_relations`); the compiler knows
their signatures anyway, since the prelude declares them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from math import atan2, degrees, radians
from typing import TYPE_CHECKING, Any

import numpy as np

from posplan.body import Body, Pose
from posplan.errors import PosplanError
from posplan.world.scene import Scene, SceneObject

if TYPE_CHECKING:
    from posplan.world.collision import SceneGeometry
    from posplan.world.task import Task
    from posplan.world.visibility import SceneView


class NoSceneError(PosplanError):
    """A spatial relation asked of a world that has no scene."""


@dataclass(frozen=True, eq=False)
class Environment:
    """The scene, the agent's name, its figure and its posture ``q`` (read-only)."""

    scene: Scene
    agent: str
    body: Body
    q: np.ndarray
    _shared: dict[str, Any] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=float)
        if q.shape != (len(self.body.params),):
            raise ValueError(f"q: expected {len(self.body.params)} posture parameters")
        q.setflags(write=False)
        object.__setattr__(self, "q", q)

    @classmethod
    def standing(
        cls,
        scene: Scene,
        body: Body,
        agent: str = "agent",
        position: tuple[float, float] = (0.0, 0.0),
        facing_deg: float = 0.0,
    ) -> Environment:
        """The figure standing in its neutral posture with the pelvis over ``position``
        [m] and facing ``facing_deg`` [deg] about +z (0 faces +x).
        """
        q = body.neutral().copy()
        q[body.param_index["Hips.x"]] = position[0]
        q[body.param_index["Hips.y"]] = position[1]
        q[body.param_index["Hips.yaw"]] = radians(facing_deg)
        return cls(scene, agent, body, q)

    @classmethod
    def from_task(cls, task: Task, body: Body | None = None) -> Environment:
        """The scene of a task file and its agent standing where ``[agent]`` puts it
        (:class:`posplan.world.task.Task`); ``body`` when the figure is already built.
        """
        spec = task.agent
        return cls.standing(
            task.scene, body or spec.body(), spec.name, spec.position, spec.facing_deg
        )

    def moved(self, position: tuple[float, float], facing_deg: float | None = None) -> Environment:
        """The same figure, posture and scene with the pelvis over the ground point
        ``position`` [m] and, when given, turned to ``facing_deg`` [deg].
        """
        q = self.q.copy()
        q[self.body.param_index["Hips.x"]] = position[0]
        q[self.body.param_index["Hips.y"]] = position[1]
        if facing_deg is not None:
            q[self.body.param_index["Hips.yaw"]] = radians(facing_deg)
        return Environment(self.scene, self.agent, self.body, q, self._shared)

    @cached_property
    def pose(self) -> Pose:
        """The figure in posture ``q`` (forward kinematics, computed once)."""
        return Pose(self.body, self.q, hands=False)

    @property
    def ground_position(self) -> np.ndarray:
        """The ground point under the pelvis (2,) [m]."""
        i = self.body.param_index
        return np.array([self.q[i["Hips.x"]], self.q[i["Hips.y"]]])

    @property
    def facing_deg(self) -> float:
        """The heading of the body's forward axis about +z [deg]."""
        f = self.pose.vector("forward_vector")
        if np.hypot(f[0], f[1]) < 1e-6:
            return degrees(float(self.q[self.body.param_index["Hips.yaw"]]))
        return degrees(atan2(f[1], f[0]))

    # --- the scene's geometry (built on first use, shared) -------------------------------

    @property
    def geometry(self) -> SceneGeometry:
        """The scene's collision geometry (:class:`posplan.world.collision.SceneGeometry`)."""
        if "geometry" not in self._shared:
            from posplan.world.collision import SceneGeometry

            self._shared["geometry"] = SceneGeometry(self.scene)
        return self._shared["geometry"]

    @property
    def sight(self) -> SceneView:
        """The scene's ray caster (:class:`posplan.world.visibility.SceneView`)."""
        if "sight" not in self._shared:
            from posplan.world.visibility import SceneView

            self._shared["sight"] = SceneView(self.scene)
        return self._shared["sight"]

    def object_named(self, name: str) -> SceneObject | None:
        return self.scene.object(name)

    def object_names(self) -> list[str]:
        return [o.name for o in self.scene.objects]
