"""Martin 2019, Fig. 3.4: the deadbeat apex-to-apex landing-angle policy, by DP and by root finding.

The spring-mass model runs at ``speed`` with apex ``apex_height`` (that fixes
its energy). For every apex height on a grid, the DP policy picks the landing
angle that minimises (y' − y*)² + γ V(y') over a fine grid of angles, with
the stride simulated by ``core.models.slip_apex``; root finding solves
y'(α) = y* on the apex return map (Brent's method on the same simulation).
The summary compares the two in degrees wherever a deadbeat angle exists.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from core.dp.problem import ActionSet, DiscountedCost, DPProblem, SolveDiverged
from core.dp.solver import solve
from core.experiments.base import Experiment, ExperimentResult, require_integers
from core.grid import Grid
from core.models import slip_apex
from core.models.base import Param

SCAN_DEG = 0.25  # bracket search step of the root finder


def _check(v: dict) -> None:
    if not v["apex_low"] > 0:
        raise ValueError("'apex_low' must be above the ground (> 0 m)")
    if not v["apex_low"] < v["apex_height"] < v["apex_high"]:
        raise ValueError("'apex_height' must lie between 'apex_low' and 'apex_high'")
    if not 0 < v["angle_low_deg"] < v["angle_high_deg"] < 90:
        raise ValueError("landing angles must satisfy 0 < angle_low_deg < angle_high_deg < 90")
    require_integers(v, ("apex_divisions", "angle_divisions"), 3)
    require_integers(v, ("max_iterations",), 1, 10**9)
    if not v["tolerance"] > 0:
        raise ValueError("'tolerance' must be positive")
    if v["apex_divisions"] * v["angle_divisions"] > 5_000_000:
        raise ValueError("apex_divisions × angle_divisions may be at most 5,000,000 strides")
    if not 0 < v["gamma"] < 1:
        raise ValueError("'gamma' must be in (0, 1)")
    slip_apex.build(v["speed"], v["apex_height"], v["mass"], v["leg_length"], v["stiffness"])


def deadbeat_angle(y: float, params: np.ndarray, low: float, high: float) -> float:
    """The landing angle (rad) that returns apex y to the target in one stride; NaN if none.

    Scans [low, high] for a sign change of y'(α) − y* among feasible strides and refines
    the steepest one with Brent's method.
    """
    target = params[slip_apex.TARGET]
    alphas = np.arange(low, high + 1e-12, np.radians(SCAN_DEG))
    miss = np.array([slip_apex.apex_return(y, a, params) - target for a in alphas])
    for k in range(len(alphas) - 1, 0, -1):
        a, b = miss[k - 1], miss[k]
        if np.isfinite(a) and np.isfinite(b) and a * b <= 0:
            return brentq(lambda al: slip_apex.apex_return(y, al, params) - target,
                          alphas[k - 1], alphas[k], xtol=1e-12)
    return np.nan


def run(v: dict, progress=None, should_stop=None) -> ExperimentResult:
    model = slip_apex.build(v["speed"], v["apex_height"], v["mass"], v["leg_length"],
                            v["stiffness"])
    grid = Grid.create([v["apex_low"]], [v["apex_high"]], [int(v["apex_divisions"])])
    low, high = np.radians(v["angle_low_deg"]), np.radians(v["angle_high_deg"])
    actions = ActionSet((low,), (high,), (int(v["angle_divisions"]),))
    # A failed stride is worth more than any miss inside the grid's height range.
    outside = 10.0 * (v["apex_high"] - v["apex_low"]) ** 2 / (1 - v["gamma"])
    problem = DPProblem(model, grid, actions, DiscountedCost(v["gamma"], outside), dt=1.0,
                        tolerance=v["tolerance"], max_iterations=int(v["max_iterations"]))
    try:
        result = solve(problem, progress=progress, should_stop=should_stop)
    except SolveDiverged:
        raise ValueError("the stride map is not finite on this grid: from some apex heights no "
                         "landing angle in [angle_low_deg, angle_high_deg] gives a stride the "
                         "model can complete (check speed, mass, stiffness, leg_length and the "
                         "apex and angle ranges)") from None

    heights = grid.axis(0)
    dp_deg = np.degrees(result.policy[:, 0].astype(np.float64))
    root_deg = np.degrees([deadbeat_angle(y, model.params, low, high) for y in heights])
    both = np.isfinite(root_deg)
    error = np.abs(dp_deg - root_deg)[both]
    summary = {
        "mean_abs_deg": float(error.mean()) if both.any() else None,
        "sd_abs_deg": float(error.std()) if both.any() else None,
        "max_abs_deg": float(error.max()) if both.any() else None,
        "states_compared": int(both.sum()),
        "states": grid.size,
        "angle_step_deg": float(np.degrees(high - low) / (int(v["angle_divisions"]) - 1)),
        "solve_wall_s": round(result.wall_s, 4),
        "iterations": result.iterations,
        "residual": result.residual,
        "solve_converged": result.converged,
        "fixed_point_angle_deg": float(np.degrees(deadbeat_angle(v["apex_height"], model.params,
                                                                 low, high))),
    }
    axes = grid.describe(["apex_height"], ["m"])
    artifacts = {
        "value": (result.value, axes, {"quantity": "cost_to_go"}),
        "dp_angle_deg": (dp_deg.astype(np.float32), axes, {"quantity": "landing_angle", "unit": "deg"}),
        "deadbeat_angle_deg": (root_deg.astype(np.float32), axes,
                               {"quantity": "landing_angle", "unit": "deg", "method": "root finding"}),
    }
    return ExperimentResult(summary, artifacts)


EXPERIMENT = Experiment(
    name="martin2019_fig3_4",
    description="Martin 2019 Fig. 3.4: apex-to-apex deadbeat landing-angle policy of the "
                "spring-mass model by dynamic programming on the apex return map, against "
                "root finding; reports the mean and s.d. of their difference in degrees.",
    params=(
        Param("speed", 5.0, "running speed at the target apex", "m/s"),
        Param("apex_height", 1.0, "target apex height", "m"),
        Param("mass", 80.0, "point mass", "kg"),
        Param("leg_length", 1.0, "leg rest length l0", "m"),
        Param("stiffness", 20000.0, "leg stiffness k", "N/m"),
        Param("apex_low", 0.9, "lowest apex height of the grid", "m"),
        Param("apex_high", 1.3, "highest apex height of the grid", "m"),
        Param("apex_divisions", 81, "apex heights on the grid"),
        Param("angle_low_deg", 40.0, "smallest landing angle tried", "deg"),
        Param("angle_high_deg", 89.0, "largest landing angle tried", "deg"),
        Param("angle_divisions", 981, "landing angles tried (0.05 degree steps by default)"),
        Param("gamma", 0.5, "discount per stride"),
        Param("tolerance", 1e-9, "convergence threshold on the max-norm change"),
        Param("max_iterations", 200, "sweep limit"),
    ),
    run=run,
    check=_check,
)
