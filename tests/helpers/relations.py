"""A standing agent before a scene, and the compiled terms the relations' tests ask with."""

from __future__ import annotations

from posplan.body import build_body
from posplan.compiler.terms import PART, Struct, list_items, make_list
from posplan.planner.simulated_world import SimulatedWorld
from posplan.world.environment import Environment
from posplan.world.scene import Scene, SceneObject, box, paper_table_scene

BODY = build_body()


def world(scene: Scene | None = None, at=(0.0, 0.0), facing: float = 0.0) -> SimulatedWorld:
    env = Environment.standing(scene or paper_table_scene(), BODY, "ag", at, facing)
    return SimulatedWorld(environment=env)


def part(name) -> Struct:
    return Struct(PART, ("ag", name))


def pos(*xyz: float):
    return make_list(list(xyz))


def values(term) -> list[float]:
    return list_items(term)[0]


def holds(answers) -> bool:
    return len(answers) > 0


def panel_scene(thickness: float = 0.002) -> Scene:
    """A 2 mm panel standing 1 m in front of the agent, 1.2–2.0 m high."""
    panel = box("panel", "board", (thickness, 1.0, 0.8), (1.0, 0.0, 1.6))
    return Scene((SceneObject("panel", (panel,)),))
