"""What the biped DP recipes share: parameters, the problem they describe, their artifacts."""

from __future__ import annotations

import math

import numpy as np

from core.biped import BipedProblem, Target, table_3_1_grids
from core.biped.problem import PHASES, AXES, UNITS
from core.experiments.base import require_integers
from core.models import smm
from core.models.base import Param
from core.models.smm import costs

# (name, lower, upper, divisions, unit): thesis Table 3.1 (the flight heights are ours)
GRID_AXES = (("flight_z", 0.6, 1.2, 31, "m"), ("alpha_deg", 40.0, 140.0, 51, "deg"),
             ("leg", 0.8, 1.0, 21, "m"), ("step", 0.25, 1.30, 36, "m"),
             ("x_dot", -1.0, 4.0, 26, "m/s"), ("z_dot", -2.0, 2.0, 21, "m/s"))

GRID_PARAMS = tuple(
    p for name, lo, hi, n, unit in GRID_AXES for p in (
        Param(f"{name}_low", lo, f"lowest {name} on the grid", unit),
        Param(f"{name}_high", hi, f"highest {name} on the grid", unit),
        Param(f"{name}_divisions", n, f"grid points along {name}")))

MODEL_PARAMS = (
    Param("mass", 80.0, "point mass m", "kg"),
    Param("leg_length", 1.0, "leg rest length l0", "m"),
    Param("gravity", 9.81, "gravitational acceleration", "m/s²"),
    Param("damping", 0.0, "leg damping b of F = k(l0 − l) + b(l0 − l) l̇ (Sec. 3.5.2); 0: "
          "springs (eq. 3.1)", "N·s/m²"),
    Param("stiffness_low", 10.0, "softest leg stiffness sampled (Table 3.1)", "m g / l0"),
    Param("stiffness_high", 90.0, "stiffest leg stiffness sampled (Table 3.1)", "m g / l0"),
)

SOLVER_PARAMS = (
    Param("dt", smm.DEFAULT_DT, "control horizon Δt (Sec. 3.5.1)", "s"),
    Param("substeps", 2, "RK4 steps per horizon"),
    Param("samples", 1, "random stiffness draws per state and improvement sweep (Algorithm 1)"),
    Param("seed", 0, "seed of the random draws"),
    Param("evaluation_sweeps", 10, "policy-evaluation sweeps after each improvement sweep"),
    Param("switch_threshold", 0.0, "value a foot placement must gain (anti-chatter, Sec. 3.4.4)"),
    Param("min_phase_time", 0.05, "rollouts: least time between phase changes (Sec. 3.4.4)", "s"),
    Param("tolerance", 1e-5, "convergence threshold on a round's mean absolute value change"),
    Param("max_rounds", 1500, "limit on improvement sweeps"),
    Param("target_tol_z", 0.03, "target box half-width in z", "m"),
    Param("target_tol_x_dot", 0.1, "target box half-width in ẋ", "m/s"),
    Param("target_tol_z_dot", 0.1, "target box half-width in ż", "m/s"),
)

# for recipes that read a finished biped job: which job, which of its solves
SOURCE_PARAMS = (
    Param("job", "", "id of a finished martin2019_basins or martin2019_biped_policy job",
          text=True),
    Param("gait", "running", "which solve of that job", choices=("walking", "running", "policy")),
)

COST_PARAMS = (
    Param("cost", "time", "running cost: minimum time (eq. 3.10), force (3.11) or positive "
          "power (3.12)", choices=tuple(costs.KINDS)),
    Param("mu_t", 1.0, "μ_t, the time scale of the discount", "1/s"),
    Param("mu_force", 1e-3, "μ_F (force cost)", "1/N"),
    Param("mu_power", 1e-3, "μ_power (power cost)", "1/W"),
    Param("mu_x_dot", 1.0, "μ_ẋ, weight of the desired-speed term", "s/m"),
    Param("fail_value", 1.0, "value of leaving the grid or falling (eq. 3.8)"),
)


# bounds of the counts that size a biped solve's memory and time (far above the defaults)
MAX_DIVISIONS = 10_000                 # points along one grid axis
MAX_PHASE_STATES = 10**8               # nodes of one phase's grid: its problem builds arrays
MAX_ROLLOUT_S = 1000.0                 # a rollout's length (its records grow with it)
MAX_ROLLOUT_STEPS = 10**7              # control horizons of one rollout (records per horizon)
COUNT_BOUNDS = {"substeps": (1, 1000), "samples": (1, 1000), "max_rounds": (1, 10**6),
                "evaluation_sweeps": (0, 10_000), "seed": (0, 2**63 - 1)}


def require_counts(v: dict, axes, phase_grids) -> None:
    """Grid divisions and solver counts within their bounds, before anything is built from
    them; ``phase_grids(v)`` gives the phases' grids (cheap: no axes yet)."""
    require_integers(v, [f"{a[0]}_divisions" for a in axes], 2, MAX_DIVISIONS)
    for key, (least, most) in COUNT_BOUNDS.items():
        if key in v:
            require_integers(v, (key,), least, most)
    if "rollout_duration" in v and not 0 < v["rollout_duration"] <= MAX_ROLLOUT_S:
        raise ValueError(f"'rollout_duration' must lie in (0, {MAX_ROLLOUT_S:g}] s")
    if "rollout_duration" in v and "dt" in v and v["dt"] > 0 \
            and v["rollout_duration"] / v["dt"] > MAX_ROLLOUT_STEPS:
        raise ValueError(f"a rollout of rollout_duration / dt = {v['rollout_duration'] / v['dt']:.3g} "
                         f"control horizons: at most {MAX_ROLLOUT_STEPS:.0e}; use a larger 'dt' "
                         "or a shorter 'rollout_duration'")
    if "min_phase_time" in v and not 0 <= v["min_phase_time"] <= MAX_ROLLOUT_S:
        raise ValueError(f"'min_phase_time' must lie in [0, {MAX_ROLLOUT_S:g}] s")
    for g in phase_grids(v):
        if g.size > MAX_PHASE_STATES:
            raise ValueError(f"a phase grid of {g.size:,} nodes: at most {MAX_PHASE_STATES:,}; "
                             "use fewer divisions")


def check(v: dict) -> None:
    """Reject bad combinations by building the problem (bounds, triangle inequality, target)."""
    require_counts(v, GRID_AXES, grids)
    for target in targets_of(v):
        problem(v, target)


def memory(v: dict) -> int:
    """Peak table bytes: one solve's working arrays plus every finished solve's results."""
    one = problem(v, targets_of(v)[0])
    results_per_state = 4 + 8 + 1 + 4  # value, policy, basin, time
    return one.table_bytes() + (len(targets_of(v)) - 1) * results_per_state * one.size


def grids(v: dict):
    axis = {name: (v[f"{name}_low"], v[f"{name}_high"], int(v[f"{name}_divisions"]))
            for name, *_ in GRID_AXES}
    for name, (lo, hi, _) in axis.items():
        if not lo < hi:
            raise ValueError(f"'{name}_low' must be below '{name}_high'")
    return table_3_1_grids(axis["flight_z"], axis["alpha_deg"], axis["leg"], axis["step"],
                           axis["x_dot"], axis["z_dot"])


def problem(v: dict, target: Target) -> BipedProblem:
    weights = costs.weights(v.get("cost", "time"), v.get("mu_t", 1.0), v.get("mu_force", 0.0),
                            v.get("mu_x_dot", 0.0), v.get("mu_power", 0.0), target.x_dot)
    return BipedProblem(
        smm.params(v["mass"], v["leg_length"], v["gravity"], v.get("damping", 0.0)), grids(v),
        target, weights,
        (v["stiffness_low"], v["stiffness_high"]), dt=v["dt"], substeps=int(v["substeps"]),
        samples=int(v["samples"]), seed=int(v["seed"]),
        evaluation_sweeps=int(v["evaluation_sweeps"]), switch_threshold=v["switch_threshold"],
        fail_value=v.get("fail_value", 1.0), tolerance=v["tolerance"],
        max_rounds=int(v["max_rounds"]))


def target(v: dict, z: float, x_dot: float, z_dot: float) -> Target:
    return Target(z, x_dot, z_dot, v["target_tol_z"], v["target_tol_x_dot"], v["target_tol_z_dot"])


def targets_of(v: dict) -> list[Target]:
    """The targets a recipe solves for: its own target_* values, or walking and running."""
    if "target_z" in v:
        return [target(v, v["target_z"], v["target_x_dot"], v["target_z_dot"])]
    return [target(v, 0.92, 1.2, 0.4), target(v, 0.95, 3.0, -1.0)]


def phase_axes(problem_: BipedProblem, q: int) -> list[dict]:
    names, units = list(AXES[q]), list(UNITS[q])
    return problem_.grids[q].describe(names, units)


def alpha_index(problem_: BipedProblem, alpha_deg: float = 90.0) -> int:
    angles = np.degrees(problem_.grids[1].axis(0))
    return int(np.argmin(np.abs(angles - alpha_deg)))


def start_state(phase: str, z: float, x_dot: float, z_dot: float) -> tuple[int, np.ndarray]:
    """A rollout start: flight at height z, or single support with the leg vertical (l = z)."""
    if phase == "flight":
        return smm.FLIGHT, np.array([z, x_dot, z_dot])
    return smm.SINGLE, np.array([np.pi / 2, z, x_dot, z_dot])


def solve_summary(problem, result) -> dict:
    times = (np.concatenate([t[np.isfinite(t)] for t in result.time]) if result.time
             else np.zeros(0))
    return {"basin_per_phase": result.basin_sizes(), "rounds": result.rounds,
            "converged": bool(result.converged), "mean_change": result.mean_change,
            "max_change": result.max_change, "wall_s": round(result.wall_s, 3),
            "samples": int(result.samples), "samples_per_s": result.samples_per_s,
            "target_states": int(problem.target_mask().sum()),
            "median_time_s": float(np.median(times)) if times.size else None,
            "peak_rss_bytes": result.peak_rss_bytes}


def tables(gait: str, problem, result) -> dict:
    out = {}
    for q, phase in enumerate(PHASES):
        axes = phase_axes(problem, q)
        out[f"{gait}_value_{phase}"] = (result.value[q], axes, {"quantity": "value",
                                                               "target": gait})
        if q > 0:   # the component axis is not "leg": single support's grid has a leg length
            legs = {"name": "stance_leg", "unit": "m g / l0", "divisions": 2,
                    "labels": ["trailing", "leading"] if q == 2 else ["stance", "unused"],
                    **({} if q == 2 else {"unused": [1]})}   # components that hold no policy
            out[f"{gait}_stiffness_{phase}"] = (result.policy[q], axes + [legs],
                                                {"quantity": "stiffness"})
    a = alpha_index(problem)
    alpha = {"alpha_deg": float(np.degrees(problem.grids[1].axis(0)[a]))}
    out[f"{gait}_value_alpha90"] = (result.value[1][a], phase_axes(problem, 1)[1:],
                                    {"quantity": "value", "target": gait, **alpha})
    if result.time is None:
        return out
    out[f"{gait}_time_alpha90"] = (result.time[1][a], phase_axes(problem, 1)[1:],
                                   {"quantity": "time_to_target", "unit": "s", "target": gait,
                                    **alpha})
    return out


def rollout_table(r) -> tuple:
    table = np.column_stack([r.time, r.state, r.phase, r.leg_force, r.feet]).astype(np.float64)
    axes = [{"name": "sample", "unit": "", "divisions": len(table)},
            {"name": "column", "unit": "", "divisions": len(ROLLOUT_COLUMNS),
             "labels": ROLLOUT_COLUMNS}]
    reached = r.reached_at if math.isfinite(r.reached_at) else None
    return table, axes, {"quantity": "rollout", "reached_at_s": reached}


ROLLOUT_COLUMNS = ["time", "x", "z", "x_dot", "z_dot", "phase", "force_0", "force_1", "foot_0",
                   "foot_1"]


def rollout_artifacts(name: str, r) -> dict:
    events_axes = [{"name": "event", "unit": "", "divisions": len(r.events)},
                   {"name": "field", "unit": "", "divisions": 3,
                    "labels": ["time", "kind (0 touchdown, 1 takeoff)", "foot_x"]}]
    return {name: rollout_table(r), f"{name}_events": (r.events.astype(np.float64), events_axes, {})}


__all__ = ["COST_PARAMS", "GRID_PARAMS", "MODEL_PARAMS", "PHASES", "SOLVER_PARAMS", "SOURCE_PARAMS", "alpha_index",
           "check", "grids", "memory", "phase_axes", "problem", "require_counts", "rollout_artifacts", "solve_summary",
           "start_state", "tables", "target", "targets_of"]
