"""Martin 2019, Fig. 1.3/3.5–3.7: minimum-time basins of walking and running and their overlap.

Two continuous-time DP solves of the bipedal spring-mass model (thesis Algorithm 1 on the
Table 3.1 grids by default), one per target: walking (ẋ 1.2 m/s, z 0.92 m, ż 0.4 m/s) and
running (ẋ 3.0, z 0.95, ż −1.0). A state is in a basin when its time to the target is
finite. The summary counts both basins, per phase, and their overlap; the artifacts hold
the value tables, the α = 90° time slices of Fig. 3.6/3.7 and the walk-to-run and
run-to-walk rollouts of Fig. 3.5 (each started on the other gait's target state).
"""

from __future__ import annotations

import numpy as np

from core.biped import PHASES, solve
from core.biped.rollout import PolicyTables, rollout
from core.experiments import biped_common as bp
from core.experiments.base import Experiment, ExperimentResult, NoCheckpoints
from core.models.base import Param

def start_of(target) -> tuple[int, np.ndarray]:
    """A state on a target: in flight when falling, else in single support with the leg
    vertical (α = 90°, l = z)."""
    return bp.start_state("flight" if target.z_dot < 0 else "single", target.z, target.x_dot,
                          target.z_dot)


def run(v: dict, progress=None, should_stop=None, checkpoints=None) -> ExperimentResult:
    checkpoints = checkpoints or NoCheckpoints(progress)
    walking_t, running_t = bp.targets_of(v)
    problems = {"walking": bp.problem(v, walking_t), "running": bp.problem(v, running_t)}
    results, resumed = {}, {}
    for gait, problem in problems.items():
        initial, start = checkpoints.resume(gait, problem.size)
        resumed[gait] = start if initial is not None else None
        results[gait] = solve(problem, progress=checkpoints.progress(gait),
                              should_stop=should_stop, initial=initial, start_round=start)
    basins = {g: np.concatenate([b.ravel() for b in r.basin]).astype(bool)
              for g, r in results.items()}
    overlap = basins["walking"] & basins["running"]
    union = basins["walking"] | basins["running"]
    summary = {
        "walking_basin_states": int(basins["walking"].sum()),
        "running_basin_states": int(basins["running"].sum()),
        "overlap_states": int(overlap.sum()),
        "overlap_fraction": float(overlap.sum() / union.sum()) if union.any() else 0.0,
        "states": problems["walking"].size,
        "states_per_phase": dict(zip(PHASES, problems["walking"].sizes)),
    }
    artifacts = {}
    for gait, result in results.items():
        summary[gait] = {**bp.solve_summary(problems[gait], result), "resumed_from": resumed[gait]}
        artifacts.update(bp.tables(gait, problems[gait], result))
    for name, start_gait, policy_gait in (("walk_to_run", "walking", "running"),
                                          ("run_to_walk", "running", "walking")):
        phase, e = start_of(problems[start_gait].target)
        r = rollout(PolicyTables.from_result(problems[policy_gait], results[policy_gait]), phase, e,
                    duration=v["rollout_duration"], min_phase_time=v["min_phase_time"])
        summary[name] = r.summary()
        artifacts.update(bp.rollout_artifacts(name, r))
    alpha = problems["walking"].grids[1].axis(0)[bp.alpha_index(problems["walking"])]
    summary["slice_alpha_deg"] = float(np.degrees(alpha))
    summary["peak_rss_bytes"] = max(r.peak_rss_bytes for r in results.values())
    return ExperimentResult(summary, artifacts)


EXPERIMENT = Experiment(
    name="martin2019_basins",
    description="Martin 2019 Fig. 1.3, 3.5–3.7: minimum-time basins of attraction of walking "
                "and running for the bipedal spring-mass model (continuous-time DP on the "
                "Table 3.1 grids), their overlap, α = 90° slices and walk↔run transitions.",
    params=bp.GRID_PARAMS + bp.MODEL_PARAMS + bp.SOLVER_PARAMS + (
        Param("rollout_duration", 3.0, "length of the transition rollouts", "s"),),
    run=run,
    check=bp.check,
    resumable=True,
    memory=bp.memory,
)
