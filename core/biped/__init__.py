"""The continuous-time DP of the bipedal spring-mass model (thesis Sec. 3.4–3.5.1)."""

from core.biped.problem import (AXES, PHASES, RUNNING, UNITS, WALKING, BipedProblem, Target,
                                table_3_1_grids)
from core.biped.solver import BipedResult, solve, split

__all__ = ["AXES", "PHASES", "RUNNING", "UNITS", "WALKING", "BipedProblem", "BipedResult",
           "Target", "solve", "split", "table_3_1_grids"]
