"""Stilman et al. 2005, Sec. II.C and Fig. 2: the constant-energy pendulum.

Solve the discounted DP of eq. (1)–(3) with the pendulum cost of eq. (5) on a
(θ, θ̇) grid, roll the greedy policy out from a spread of initial states, and
count how many trajectories settle on the constant-energy limit cycle (the
bottom of the value function's elliptical valley): a trajectory has settled
when |E − E_des| stays below ``energy_tolerance`` over the last
``settle_window_s`` seconds.
"""

from __future__ import annotations

import numpy as np

from core.dp.problem import ActionSet, DiscountedCost, DPProblem
from core.dp.rollout import rollout
from core.dp.solver import require_bounded_sweeps, solve, table_bytes
from core.experiments.base import Experiment, ExperimentResult, require_integers
from core.grid import Grid
from core.models import get_model
from core.models.base import Param
from core.models.pendulum import MODEL as PENDULUM, energy

_DEFAULT_E_DES = next(p.default for p in PENDULUM.params if p.name == "energy_desired")


MAX_TORQUES = 10_000              # candidate torques per state
MAX_ROLLOUTS_PER_AXIS = 1000
MAX_ROLLOUT_STEPS = 10**6


def _check(v: dict) -> None:
    require_integers(v, ("theta_divisions", "velocity_divisions"), 2)
    for key in ("velocity_limit", "torque_limit", "dt", "duration_s", "settle_window_s",
                "energy_tolerance", "tolerance"):
        if v[key] <= 0:
            raise ValueError(f"'{key}' must be positive")
    if not 0 < v["gamma"] < 1:
        raise ValueError("'gamma' must be in (0, 1)")
    if v["settle_window_s"] >= v["duration_s"]:
        raise ValueError("'settle_window_s' must be shorter than 'duration_s'")
    if v["theta_divisions"] * v["velocity_divisions"] > 2_000_000:
        raise ValueError(f"theta_divisions × velocity_divisions = "
                         f"{int(v['theta_divisions'] * v['velocity_divisions']):,} grid states: at "
                         "most 2,000,000")
    require_integers(v, ("torque_divisions",), 2, MAX_TORQUES)
    require_integers(v, ("rollouts_theta", "rollouts_velocity"), 2, MAX_ROLLOUTS_PER_AXIS)
    require_integers(v, ("max_iterations",), 1, 10**9)
    if not v["dt"] <= v["duration_s"] <= MAX_ROLLOUT_STEPS * v["dt"]:
        raise ValueError(f"'duration_s' must hold from 1 to {MAX_ROLLOUT_STEPS:,} steps of 'dt'")
    require_bounded_sweeps(_problem(v))     # builds the model too: its parameters' checks


def memory(v: dict) -> int:
    """The solve's tables and the rollouts' records: per start and step the state, the
    torque and the energy in float64, and their float32 copies for the artifacts."""
    starts = int(v["rollouts_theta"]) * int(v["rollouts_velocity"])
    return table_bytes(_problem(v)) + starts * (_rollout_steps(v) + 1) * 4 * (8 + 4)


def _rollout_steps(v: dict) -> int:
    return int(round(v["duration_s"] / v["dt"]))


def _problem(v: dict) -> DPProblem:
    model = get_model("pendulum").resolve({"alpha": v["alpha"], "energy_desired": v["energy_desired"],
                                           "damping": v["damping"]})
    w = v["velocity_limit"]
    grid = Grid.create([-np.pi, -w], [np.pi, w],
                       [int(v["theta_divisions"]), int(v["velocity_divisions"])], [True, False])
    torque = v["torque_limit"]
    actions = ActionSet((-torque,), (torque,), (int(v["torque_divisions"]),))
    return DPProblem(model, grid, actions, DiscountedCost(v["gamma"]), dt=v["dt"],
                     tolerance=v["tolerance"], max_iterations=int(v["max_iterations"]))


def _initial_states(v: dict) -> np.ndarray:
    theta = np.linspace(-np.pi, np.pi, int(v["rollouts_theta"]), endpoint=False)
    spread = 0.75 * v["velocity_limit"]
    omega = np.linspace(-spread, spread, int(v["rollouts_velocity"]))
    return np.array([[a, b] for a in theta for b in omega])


def valley_energy_error(problem: DPProblem, value: np.ndarray, energy_desired: float) -> float:
    """Mean |E − E_des| along the bottom of the value function's valley (Fig. 2).

    For each hip angle the swing at E_des can reach, take the positive velocity where V is
    lowest: if the valley is the constant-energy cycle, its energy is E_des.
    """
    theta, omega = problem.grid.axis(0), problem.grid.axis(1)
    positive = omega > 0
    errors = []
    for i, th in enumerate(theta):
        j = np.argmin(value[i, positive])
        e = energy(th, omega[positive][j], problem.model.params)
        reachable = energy(th, 0.0, problem.model.params) < energy_desired
        if reachable:
            errors.append(abs(e - energy_desired))
    return float(np.mean(errors)) if errors else float("nan")


def run(v: dict, progress=None, should_stop=None) -> ExperimentResult:
    problem = _problem(v)
    result = solve(problem, progress=progress, should_stop=should_stop)
    steps = _rollout_steps(v)
    trajectories = rollout(problem, result.value, _initial_states(v), steps)
    p = problem.model.params
    e = energy(trajectories.states[:, :, 0], trajectories.states[:, :, 1], p)
    window = max(1, int(round(v["settle_window_s"] / v["dt"])))
    error = np.abs(e[:, -window:] - v["energy_desired"])
    settled = error.max(axis=1) <= v["energy_tolerance"]
    wrapped = np.angle(np.exp(1j * trajectories.states[:, -window:, 0]))
    amplitude = np.degrees(np.abs(wrapped).max(axis=1))
    summary = {
        "solve_wall_s": round(result.wall_s, 4),
        "iterations": result.iterations,
        "residual": result.residual,
        "solve_converged": result.converged,
        "backups_per_s": result.backups_per_s,
        "states": problem.grid.size,
        "trajectories": int(len(settled)),
        "converged_fraction": float(settled.mean()),
        "energy_error_final": float(error.mean()),
        "energy_error_final_max": float(error.max()),
        "energy_desired": float(v["energy_desired"]),
        "limit_cycle_amplitude_deg": float(np.median(amplitude[settled])) if settled.any() else None,
        "valley_energy_error": valley_energy_error(problem, result.value, v["energy_desired"]),
    }
    axes = problem.grid.describe(list(problem.model.state_names), list(problem.model.state_units))
    traj_axes = [{"name": "trajectory", "unit": "", "divisions": len(settled)},
                 {"name": "time", "unit": "s", "lower": 0.0, "upper": steps * v["dt"],
                  "divisions": steps + 1}]
    artifacts = {
        "value": (result.value, axes, {"quantity": "cost_to_go"}),
        "policy": (result.policy, axes + [{"name": "action", "unit": "N*m", "labels": ["hip_torque"],
                                           "units": ["N*m"], "divisions": 1}],
                   {"quantity": "hip_torque"}),
        "rollout_states": (trajectories.states.astype(np.float32),
                           traj_axes + [{"name": "state", "unit": "", "labels": ["theta", "theta_dot"],
                                         "divisions": 2}], {"quantity": "state"}),
        "rollout_energy": (e.astype(np.float32), traj_axes, {"quantity": "energy", "unit": "J"}),
    }
    return ExperimentResult(summary, artifacts)


EXPERIMENT = Experiment(
    name="stilman2005_pendulum",
    description="Stilman 2005 Sec. II.C / Fig. 2: DP for the constant-energy pendulum, then "
                "rollouts from a spread of initial states; reports how many settle on the "
                "constant-energy limit cycle and how close they get.",
    params=(
        Param("theta_divisions", 121, "grid points in hip angle (periodic, one full turn)"),
        Param("velocity_divisions", 121, "grid points in hip velocity"),
        Param("velocity_limit", 12.0, "hip velocity bound of the grid", "rad/s"),
        Param("torque_limit", 1.8, "hip torque bound (Table I)", "N*m"),
        Param("torque_divisions", 21, "candidate torques"),
        Param("alpha", 10.0, "weight of the energy error", "1/J^2"),
        Param("energy_desired", _DEFAULT_E_DES, "E_des (default: a 60 degree swing)", "J"),
        Param("damping", 0.0, "viscous hip friction", "N*m*s/rad"),
        Param("gamma", 0.99, "discount per step"),
        Param("dt", 0.02, "step of the backup and of the rollouts", "s"),
        Param("tolerance", 1e-5, "convergence threshold on the max-norm change"),
        Param("max_iterations", 20000, "sweep limit"),
        Param("rollouts_theta", 8, "initial hip angles (spread over a full turn)"),
        Param("rollouts_velocity", 8, "initial hip velocities (within 75% of the bound)"),
        Param("duration_s", 10.0, "length of each rollout", "s"),
        Param("settle_window_s", 2.0, "final window over which the energy error is judged", "s"),
        Param("energy_tolerance", 0.05, "largest |E - E_des| counted as settled", "J"),
    ),
    run=run,
    check=_check,
    memory=memory,
)
