"""Martin 2019, Sec. 3.4–3.5.1: one continuous-time policy of the bipedal spring-mass model.

A DP solve (thesis Algorithm 1, Table 3.1 grids by default) for any target (z, ẋ, ż) and
any of the running costs of eq. 3.10–3.12, then a rollout of the policy from a chosen start.
The artifacts hold the value and stiffness tables of every phase, the α = 90° slice of the
time to the target (minimum-time cost) and the rollout with its events.
"""

from __future__ import annotations

import numpy as np

from core.biped import solve
from core.biped.rollout import PolicyTables, rollout
from core.experiments import biped_common as bp
from core.experiments.base import Experiment, ExperimentResult, NoCheckpoints
from core.models.base import Param


def run(v: dict, progress=None, should_stop=None, checkpoints=None) -> ExperimentResult:
    checkpoints = checkpoints or NoCheckpoints(progress)
    problem = bp.problem(v, bp.targets_of(v)[0])
    initial, start = checkpoints.resume("policy", problem.size)
    result = solve(problem, progress=checkpoints.progress("policy"), should_stop=should_stop,
                   initial=initial, start_round=start)
    summary = {**bp.solve_summary(problem, result), "states": problem.size,
               "basin_states": int(sum(result.basin_sizes().values())),
               "resumed_from": start if initial is not None else None}
    artifacts = bp.tables("policy", problem, result)
    phase, e = bp.start_state(v["start_phase"], v["start_z"], v["start_x_dot"], v["start_z_dot"])
    r = rollout(PolicyTables.from_result(problem, result), phase, e, duration=v["rollout_duration"],
                min_phase_time=v["min_phase_time"])
    summary["rollout"] = r.summary()
    artifacts.update(bp.rollout_artifacts("rollout", r))
    return ExperimentResult(summary, artifacts)


def check(v: dict) -> None:
    bp.check(v)
    if not (0 < v["start_z"] <= v["leg_length"] or v["start_phase"] == "flight"):
        raise ValueError("a single-support start needs 0 < start_z <= leg_length")
    phase, e = bp.start_state(v["start_phase"], v["start_z"], v["start_x_dot"], v["start_z_dot"])
    grid = bp.grids(v)[phase]
    if np.any(e < np.array(grid.lower)) or np.any(e > np.array(grid.upper)):
        raise ValueError(f"the rollout start {e.round(4).tolist()} lies outside the "
                         f"{bp.PHASES[phase]} grid")


EXPERIMENT = Experiment(
    name="martin2019_biped_policy",
    description="Martin 2019 Sec. 3.4-3.5.1: a continuous-time policy of the bipedal "
                "spring-mass model for any target (z, x_dot, z_dot) and running cost "
                "(eq. 3.10-3.12), solved by DP on the Table 3.1 grids, with a rollout.",
    params=bp.GRID_PARAMS + bp.MODEL_PARAMS + bp.SOLVER_PARAMS + bp.COST_PARAMS + (
        Param("target_z", 0.95, "target height of the mass (default: running, Fig. 3.6)", "m"),
        Param("target_x_dot", 3.0, "target forward speed", "m/s"),
        Param("target_z_dot", -1.0, "target vertical speed", "m/s"),
        Param("start_phase", "single", "phase of the rollout start", choices=("flight", "single")),
        Param("start_z", 0.92, "rollout start height (single support: leg vertical, l = z)", "m"),
        Param("start_x_dot", 1.2, "rollout start forward speed", "m/s"),
        Param("start_z_dot", 0.4, "rollout start vertical speed", "m/s"),
        Param("rollout_duration", 3.0, "length of the rollout", "s"),
    ),
    run=run,
    check=check,
    resumable=True,
    memory=bp.memory,
)
