"""Martin 2019, Fig. 1.3/3.5–3.7: minimum-time basins of walking and running and their overlap.

Two continuous-time DP solves of the bipedal spring-mass model (thesis Algorithm 1 on the
Table 3.1 grids by default), one per target: walking (ẋ 1.2 m/s, z 0.92 m, ż 0.4 m/s) and
running (ẋ 3.0, z 0.95, ż −1.0). A state is in a basin when its time to the target is
finite. The summary counts both basins, per phase, and their overlap; the artifacts hold
the value tables, the α = 90° time slices of Fig. 3.6/3.7 and the walk-to-run and
run-to-walk rollouts of Fig. 3.5 (each started on the other gait's target state).
"""

from __future__ import annotations

import math

import numpy as np

from core.biped import PHASES, solve
from core.biped.rollout import rollout
from core.experiments import biped_params as bp
from core.experiments.base import Experiment, ExperimentResult
from core.models import smm
from core.models.base import Param

GAITS = ("walking", "running")
ROLLOUT_COLUMNS = ["time", "x", "z", "x_dot", "z_dot", "phase", "force_0", "force_1", "foot_0",
                   "foot_1"]


def start_of(target) -> tuple[int, np.ndarray]:
    """A state on a target: flight when falling below the leg's reach is impossible, else
    single support with the leg vertical (α = 90°, l = z)."""
    if target.z_dot < 0:
        return smm.FLIGHT, np.array([target.z, target.x_dot, target.z_dot])
    return smm.SINGLE, np.array([np.pi / 2, target.z, target.x_dot, target.z_dot])


def run(v: dict, progress=None, should_stop=None) -> ExperimentResult:
    walking_t, running_t = bp.targets_of(v)
    problems = {"walking": bp.problem(v, walking_t), "running": bp.problem(v, running_t)}
    results = {g: solve(p, progress=progress, should_stop=should_stop) for g, p in problems.items()}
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
        summary[gait] = _solve_summary(problems[gait], result)
        artifacts.update(_tables(gait, problems[gait], result))
    for name, start_gait, policy_gait in (("walk_to_run", "walking", "running"),
                                          ("run_to_walk", "running", "walking")):
        phase, e = start_of(problems[start_gait].target)
        r = rollout(problems[policy_gait], results[policy_gait], phase, e,
                    duration=v["rollout_duration"], min_phase_time=v["min_phase_time"])
        summary[name] = r.summary()
        artifacts[name] = _rollout_table(r)
        artifacts[f"{name}_events"] = (
            r.events.astype(np.float64),
            [{"name": "event", "unit": "", "divisions": len(r.events)},
             {"name": "field", "unit": "", "divisions": 3,
              "labels": ["time", "kind (0 touchdown, 1 takeoff)", "foot_x"]}], {})
    alpha = problems["walking"].grids[1].axis(bp.alpha_index(problems["walking"]))
    summary["slice_alpha_deg"] = float(np.degrees(alpha))
    summary["peak_rss_bytes"] = max(r.peak_rss_bytes for r in results.values())
    return ExperimentResult(summary, artifacts)


def _solve_summary(problem, result) -> dict:
    finite = [t[np.isfinite(t)] for t in result.time]
    times = np.concatenate(finite) if finite else np.zeros(0)
    return {"basin_per_phase": result.basin_sizes(), "rounds": result.rounds,
            "converged": bool(result.converged), "mean_change": result.mean_change,
            "max_change": result.max_change, "wall_s": round(result.wall_s, 3),
            "samples": int(result.samples), "samples_per_s": result.samples_per_s,
            "target_states": int(problem.target_mask().sum()),
            "median_time_s": float(np.median(times)) if times.size else None,
            "peak_rss_bytes": result.peak_rss_bytes}


def _tables(gait: str, problem, result) -> dict:
    out = {}
    for q, phase in enumerate(PHASES):
        axes = bp.phase_axes(problem, q)
        out[f"{gait}_value_{phase}"] = (result.value[q], axes, {"quantity": "kruzkov_value",
                                                               "target": gait})
        if q > 0:
            out[f"{gait}_stiffness_{phase}"] = (
                result.policy[q], axes + [{"name": "leg", "unit": "m g / l0", "divisions": 2,
                                           "labels": ["trailing", "leading"] if q == 2
                                           else ["stance", "unused"]}],
                {"quantity": "stiffness"})
    a = bp.alpha_index(problem)
    out[f"{gait}_time_alpha90"] = (result.time[1][a], bp.phase_axes(problem, 1)[1:],
                                   {"quantity": "time_to_target", "unit": "s", "target": gait,
                                    "alpha_deg": float(np.degrees(problem.grids[1].axis(0)[a]))})
    return out


def _rollout_table(r) -> tuple:
    table = np.column_stack([r.time, r.state, r.phase, r.leg_force, r.feet]).astype(np.float64)
    axes = [{"name": "sample", "unit": "", "divisions": len(table)},
            {"name": "column", "unit": "", "divisions": len(ROLLOUT_COLUMNS),
             "labels": ROLLOUT_COLUMNS}]
    reached = r.reached_at if math.isfinite(r.reached_at) else None
    return table, axes, {"quantity": "rollout", "reached_at_s": reached}


EXPERIMENT = Experiment(
    name="martin2019_basins",
    description="Martin 2019 Fig. 1.3, 3.5–3.7: minimum-time basins of attraction of walking "
                "and running for the bipedal spring-mass model (continuous-time DP on the "
                "Table 3.1 grids), their overlap, α = 90° slices and walk↔run transitions.",
    params=bp.GRID_PARAMS + bp.MODEL_PARAMS + bp.SOLVER_PARAMS + (
        Param("rollout_duration", 3.0, "length of the transition rollouts", "s"),),
    run=run,
    check=bp.check,
)
