"""Grid dynamic programming: semi-Lagrangian value iteration on Numba kernels."""

from core.dp.problem import (ActionSet, DiscountedCost, DPProblem, DPResult, MinTimeCost,
                             SolveCancelled, SolveDiverged, SweepProgress)

__all__ = ["ActionSet", "DiscountedCost", "DPProblem", "DPResult", "MinTimeCost",
           "SolveCancelled", "SolveDiverged", "SweepProgress"]
