"""What a task file describes: a :class:`Task` (the goal, the rule files, the agent, the scene)
and its :class:`AgentSpec` (DESIGN.md §9; paper §1, figure 1).
:func:`posplan.world.taskfile.load_task` builds them from a ``task.toml``; units are metres,
kilograms, degrees and radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from posplan.body.kinematics import Pose
    from posplan.body.model import Body
    from posplan.world.scene import Scene

__all__ = ["AgentSpec", "Task"]


@dataclass(frozen=True)
class AgentSpec:
    """The agent of ``[agent]``: who it is and where it stands.

    ``stature`` [m] and ``mass`` [kg] are the figure's measures (given, or derived from
    ``percentile`` of the ANSUR II population of ``sex``, see
    :func:`posplan.body.anthropometry.measures`); ``position`` is the ground point under the
    pelvis ``(x, y)`` [m]; ``facing_deg`` [deg] and ``facing_rad`` [rad] the heading about +z
    (0 faces +x); ``profiles`` name agent profiles defined in the rules (``weak-waist``).
    """

    name: str
    sex: str
    stature: float
    mass: float
    percentile: float | None
    position: tuple[float, float]
    facing_deg: float
    facing_rad: float
    profiles: tuple[str, ...]

    def body(self) -> Body:
        """The figure built from these measures."""
        from posplan.body.model import build_body

        return build_body(self.stature, self.mass, self.sex, self.percentile)

    def standing_pose(self, body: Body | None = None) -> Pose:
        """The neutral standing posture with the root moved to ``position`` and turned to
        ``facing`` (posture parameters ``Hips.x``, ``Hips.y``, ``Hips.yaw``).
        """
        from posplan.body.kinematics import Pose

        body = body or self.body()
        q = body.neutral().copy()
        q[body.param_index["Hips.x"]] += self.position[0]
        q[body.param_index["Hips.y"]] += self.position[1]
        q[body.param_index["Hips.yaw"]] += self.facing_rad
        return Pose(body, q)


@dataclass(frozen=True, eq=False)
class Task:
    """One problem: ``goal`` (rule-language text), ``rules`` (absolute paths of the extra
    rule files, loaded beside the standard library), ``agent``, ``scene``; optional
    ``solver`` (a positioner backend's name, ``posplan solvers``), ``seed`` (for the
    solvers' random starts) and ``description``. ``path`` is the task file as given;
    ``search_path`` the extra folders its files and the rules' imports may come from
    (resolved; the rule compiler takes them as its ``search_path``).
    """

    path: Path
    goal: str
    rules: tuple[Path, ...]
    agent: AgentSpec
    scene: Scene
    solver: str | None = None
    seed: int | None = None
    description: str = ""
    search_path: tuple[Path, ...] = ()
