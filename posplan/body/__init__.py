"""The human figure (paper §2.1; DESIGN.md §8): skeleton, masses, control points, kinematics."""

from posplan.body.anthropometry import BodyError, Measures, measures
from posplan.body.kinematics import Pose
from posplan.body.model import Body, build_body

__all__ = ["Body", "BodyError", "Measures", "Pose", "build_body", "measures"]
