"""Plan the tool-shed tasks and print each plan's chart and goal tree.

    python examples/tool_shed/plan_shed.py [TASK]

TASK defaults to ``fetch-and-close(ag, T)``; try ``close-first(ag, T)`` (a protection is
retracted and achieved again) or ``impossible(ag, T)`` (no plan, and why).
"""

from __future__ import annotations

import sys
from pathlib import Path

from posplan.compiler import compile_rules
from posplan.compiler.writer import pretty
from posplan.errors import PosplanError
from posplan.planner.plan import Planner
from posplan.planner.simulated_world import SimulatedWorld

HERE = Path(__file__).resolve().parent


def main(task: str) -> int:
    program = compile_rules([HERE / "shed.rules"])
    world = SimulatedWorld.from_text(
        (HERE / "shed.world").read_text(encoding="utf-8"), "shed.world"
    )
    try:
        result = Planner(program, world).plan_task(task)
    except PosplanError as exc:
        print(exc.render(), file=sys.stderr)
        return exc.exit_code
    for name, value in result.bindings.items():
        print(f"{name} = {pretty(value)}")
    for entry in result.chart:
        print(f"{entry.start:6.2f} - {entry.end:6.2f} s  {pretty(entry.action)}")
    print(result.tree.render())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "fetch-and-close(ag, T)"))
