"""The discrete gait-event DP of the bipedal spring-mass model (thesis Sec. 3.5.2)."""

from core.biped.gait_events.problem import (AXES, POLICY_COLUMNS, UNITS, GaitEventProblem,
                                            table_3_2_grids)
from core.biped.gait_events.solver import solve

__all__ = ["AXES", "POLICY_COLUMNS", "UNITS", "GaitEventProblem", "solve", "table_3_2_grids"]
