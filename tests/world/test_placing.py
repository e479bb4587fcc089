"""How far the body must turn (paper Table 5, §2.2 rule 6): ``turn-angle``, asked of the
standing agent before the paper's table (:mod:`posplan.world.placing`; ``position-of``'s
answers are tested in ``tests/solvers/test_placing_relations.py``).
"""

from __future__ import annotations

from math import pi

import numpy as np
import pytest
from helpers.relations import pos, world

from posplan.compiler.terms import Var
from posplan.world.placing import turn_angle

# --- turn-angle ---------------------------------------------------------------------------


def test_turn_angle_to_a_target_behind_ahead_and_beside(rel):
    w = world()
    assert turn_angle(w, "ag", pos(-1.0, 0.0, 0.0), Var(0))[0][2] == pytest.approx(pi)
    assert abs(turn_angle(w, "ag", pos(-1.0, -0.01, 0.0), Var(0))[0][2]) == pytest.approx(
        pi, abs=0.02
    )
    assert turn_angle(w, "ag", pos(0.0, 1.0, 0.0), Var(0))[0][2] == pytest.approx(pi / 2)
    # An object is a position: the direction from the pelvis to it (the block is ahead).
    block = turn_angle(w, "ag", "block", Var(0))[0][2]
    assert block == pytest.approx(np.arctan2(0.1, 1.0))
    behind = world(facing=180.0)
    assert abs(turn_angle(behind, "ag", "block", Var(0))[0][2]) == pytest.approx(pi, abs=0.11)
    assert turn_angle(w, "ag", pos(0.0, 1.0, 0.0), pi / 2)
    assert turn_angle(w, "ag", pos(0.0, 1.0, 0.0), 0.0) == []
    assert turn_angle(w, "ag", pos(0.0, 0.0, 1.0), Var(0)) == []  # straight up: no turn
