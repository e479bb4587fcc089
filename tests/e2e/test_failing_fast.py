"""Failing fast (issue "failing well"; paper §3.1: the planner explains a goal it cannot
reduce): a reach that no placement of the body can do, for a reason of the goal, the hand
and the scene alone (:mod:`posplan.solvers.discrete.prechecks`), ends without a positioner
call, with the physical cause on the explanation's first line: the object, the body part and
the measured shortfall. (A pick-up of the same phone fails earlier, on the view: the board
hides it from the eyes.)
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.tasks import object_text

from posplan.pipeline.plan_task import plan_task
from posplan.world.taskfile import load_task

AGENT = """
[task]
goal = "{goal}(agent, phone)"

[agent]
name = "agent"
position = [0.0, 0.0]
facing = 0.0
"""


def _slot(gap: float) -> str:
    """A cabinet 0.9 m ahead: a shelf board with its top at 0.80 m and a board over it whose
    underside is ``gap`` [m] higher, side walls and a back.
    """
    return object_text(
        "cabinet",
        (0.9, 0.0, 0.0),
        [
            ("shelf", "box = [0.35, 0.8, 0.02]", (0, 0, 0.79)),
            ("board", "box = [0.35, 0.8, 0.02]", (0, 0, 0.81 + gap)),
            ("left", "box = [0.35, 0.02, 1.2]", (0, 0.41, 0.6)),
            ("right", "box = [0.35, 0.02, 1.2]", (0, -0.41, 0.6)),
            ("back", "box = [0.02, 0.84, 1.2]", (0.185, 0, 0.6)),
        ],
        movable=False,
    )


def _phone(x: float) -> str:
    return object_text(
        "phone", (x, 0.0, 0.8), [("body", "box = [0.15, 0.075, 0.01]", (0, 0, 0.005))], True
    )


@pytest.mark.parametrize("gap", [0.02, 0.03])
def test_a_phone_under_a_board_too_low_for_a_hand_fails_fast_naming_both(tmp_path: Path, gap):
    path = tmp_path / "task.toml"
    path.write_text(AGENT.format(goal="reach") + "\n" + _slot(gap) + "\n" + _phone(0.9))
    plan = plan_task(load_task(path), execute=False)
    assert not plan.ok
    assert plan.solves == 0  # no positioner call: the goal alone fails
    # Fast in work, not in seconds (a loaded machine says nothing of the code): after the
    # goal-level nogood the planner still tries the lowering alternatives the reach was posed
    # under, about 6,500 engine steps today (some 2 s), and never a placement search.
    assert plan.steps < 20_000
    first = plan.explanation.render().splitlines()[0]
    assert first.startswith("no plan: the right hand cannot fit at the phone: cabinet.board is ")
    assert "mm thick" in first and "mm short" in first


def test_the_same_slot_with_room_for_the_hand_is_not_refused_by_the_pre_checks(tmp_path: Path):
    # 12 cm over the shelf: the phone is picked up (the pre-checks claim nothing).
    path = tmp_path / "task.toml"
    path.write_text(AGENT.format(goal="pick-up") + "\n" + _slot(0.12) + "\n" + _phone(0.85))
    plan = plan_task(load_task(path), execute=False)
    assert plan.ok, plan.explanation.render() if plan.explanation else ""
