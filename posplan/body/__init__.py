"""The human figure (paper §2.1; DESIGN.md §8): skeleton, masses, control points, kinematics.

May import: the ground only (``posplan.errors``); the world, the solvers and the motion
import the body, never the other way round (DESIGN.md §3).
"""

from posplan.body.anthropometry import BodyError, Measures, measures
from posplan.body.kinematics import Pose
from posplan.body.model import Body, build_body

__all__ = ["Body", "BodyError", "Measures", "Pose", "build_body", "measures"]
