"""Morimoto, Zeglin and Atkeson 2003, Sec. V (Tables VII and VIII): swing-leg trajectories.

The two-link swing leg (``core.models.swing_leg``) moves from (θ1, θ2) = (15°, 0°) to
(−20°, 20°) in 0.3 s with 1 ms steps (N = 300). A hand-tuned PD servo tracks a minimum-jerk
path between the two postures; its simulated trajectory is the nominal x^d, and its torques
the initial controls, of a standard DDP and a minimax DDP design (P = 0.1 I, R = 10 I,
P_N = diag(5000, 5000, 10, 10), G = 20 I, eq. 13–14). Each controller, the DDP ones as their
local policies u = u_opt + K (x − x_opt) (eq. 2), then runs on ``trials`` perturbed legs
standing in for the real robot: link masses off by up to ±``mass_error``, and unmodelled
viscous joint friction (eq. 12) up to ``friction_max``. The summary holds Table VII (the
terminal deviation Σ|θ_i − θ_i^d| in degrees) and Table VIII (the control cost (1/N)Σ‖u‖²),
averaged over the trials.
"""

from __future__ import annotations

import numpy as np

from core.ddp import DDPProblem, solve
from core.ddp.solver import first_non_finite
from core.ddp.spec import (MAX_DT, MAX_WEIGHT, MODELS, control_axes, state_axes,
                           trajectory_artifacts)
from core.ddp.spec import summary as design_summary
from core.experiments.base import (Experiment, ExperimentResult, Stages,
                                   require_integers)
from core.models import swing_leg as leg
from core.models.base import MAX_MODEL_PARAM, Param

METHODS = ("pd", "ddp", "minimax")


def _path(start, goal, steps, dt):
    """Minimum-jerk joint path (N + 1, 4): angles and rates."""
    s = np.linspace(0.0, 1.0, steps + 1)
    shape = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    rate = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / (steps * dt)
    out = np.empty((steps + 1, 4))
    out[:, :2] = start + (goal - start) * shape[:, None]
    out[:, 2:] = (goal - start) * rate[:, None]
    return out


def run_pd(p, path, kp, kd, dt):
    """The PD servo τ = K_p (θ_d − θ) + K_d (θ̇_d − θ̇) on leg ``p``: states and torques."""
    steps = len(path) - 1
    x, u = np.empty((steps + 1, 4)), np.empty((steps, 2))
    x[0] = path[0]
    none = np.zeros(0)
    for i in range(steps):
        u[i] = kp * (path[i, :2] - x[i, :2]) + kd * (path[i, 2:] - x[i, 2:])
        leg.step(x[i], u[i], none, p, dt, x[i + 1])
    return x, u


def _require_finite(x, what: str, dt: float) -> None:
    i = first_non_finite(x)
    if i is not None:
        raise ValueError(f"{what} diverges (not finite from step {i}, t = {i * dt:g} s): the "
                         f"PD gains are too stiff for dt = {dt:g} s")


def run_policy(p, result, dt):
    """The DDP local policy u = u_opt + K (x − x_opt) on leg ``p``."""
    steps = len(result.u)
    x, u = np.empty((steps + 1, 4)), np.empty((steps, 2))
    x[0] = result.x[0]
    none = np.zeros(0)
    for i in range(steps):
        u[i] = result.policy(i, x[i])
        leg.step(x[i], u[i], none, p, dt, x[i + 1])
    return x, u


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def _sample_sd(values: list[float]) -> float | None:
    """The trials' sample standard deviation; one trial has none (None, not 0)."""
    return float(np.std(values, ddof=1)) if len(values) > 1 else None


def trial_legs(v: dict) -> list[np.ndarray]:
    rng = np.random.default_rng(int(v["seed"]))
    nominal, legs = leg.params(), []
    for _ in range(int(v["trials"])):
        scale = 1.0 + rng.uniform(-v["mass_error"], v["mass_error"], 2)
        friction = rng.uniform(0.0, v["friction_max"], 2)
        legs.append(leg.params(thigh_mass=nominal[leg.M1] * scale[0],
                               shank_mass=nominal[leg.M2] * scale[1],
                               hip_friction=friction[0], knee_friction=friction[1]))
    return legs


def design(v: dict, nominal_x, nominal_u, minimax: bool, should_stop=None):
    G = v["G"] * np.eye(2) if minimax else np.zeros((0, 0))
    pb = DDPProblem(leg.step, leg.params(), v["dt"], nominal_x[0], nominal_u, nominal_x,
                    v["P"] * np.eye(4), v["R"] * np.eye(2),
                    np.diag([v["P_N_angle"]] * 2 + [v["P_N_rate"]] * 2), G,
                    second_order=bool(v["second_order"]), max_iterations=int(v["max_iterations"]),
                    raise_G=minimax and bool(v["raise_G"]), jacobian=leg.jacobian)
    return solve(pb, should_stop=should_stop)


def run(v: dict, progress=None, should_stop=None) -> ExperimentResult:
    dt, steps = v["dt"], int(round(v["duration"] / v["dt"]))
    start = np.radians([v["start_hip_deg"], v["start_knee_deg"]])
    goal = np.radians([v["goal_hip_deg"], v["goal_knee_deg"]])
    path = _path(start, goal, steps, dt)
    kp, kd = np.array([v["kp_hip"], v["kp_knee"]]), np.array([v["kd_hip"], v["kd_knee"]])
    nominal_x, nominal_u = run_pd(leg.params(), path, kp, kd, dt)
    _require_finite(nominal_x, "the PD servo's nominal trajectory", dt)
    nominal_x[-1] = [*goal, 0.0, 0.0]  # the terminal target of eq. (14)
    stages, designs = Stages(len(METHODS[1:]) + 1, progress, should_stop), {}   # designs, trials
    for m in METHODS[1:]:
        stages.begin(f"the {m} design")
        with stages.naming_cancels():
            designs[m] = design(v, nominal_x, nominal_u, m == "minimax", should_stop)
    stages.begin("the trials")
    # a design whose gains are NaN has no local policy to run (its stop says why)
    runnable = [m for m in METHODS if m == "pd" or np.isfinite(designs[m].gains).all()]
    deviation, cost = {m: [] for m in METHODS}, {m: [] for m in METHODS}
    diverged = {m: 0 for m in runnable}
    for n, p in enumerate(trial_legs(v)):
        stages.check(f"{n} trials run")
        for m in runnable:
            x, u = run_pd(p, path, kp, kd, dt) if m == "pd" else run_policy(p, designs[m], dt)
            diverged[m] += first_non_finite(x) is not None
            deviation[m].append(float(np.degrees(np.abs(x[-1, :2] - goal).sum())))
            cost[m].append(float(np.mean(np.sum(u * u, axis=1))))
    # a trial that diverged makes its controller's means NaN (null in the summary): "diverged"
    # says how many did; a design without a policy has no trials (null, listed in "no_policy")
    summary = {"table7": {m: _mean(deviation[m]) for m in METHODS},
               "table8": {m: _mean(cost[m]) for m in METHODS},
               "table7_sd": {m: _sample_sd(deviation[m]) for m in METHODS},
               "diverged": diverged, "no_policy": [m for m in METHODS if m not in runnable],
               "steps": steps,
               "designs": {m: design_summary(r) for m, r in designs.items()}}
    model, timed = MODELS["swing_leg"], {"dt": dt}
    artifacts = {"nominal_x": (nominal_x, state_axes(model, steps + 1), timed),
                 "nominal_u": (nominal_u, control_axes(model, steps), timed)}
    for m, r in designs.items():
        artifacts.update(trajectory_artifacts("swing_leg", r, dt, f"{m}_"))
    return ExperimentResult(summary, artifacts)


def check(v: dict) -> None:
    require_integers(v, ("trials",), 1, 1000)
    require_integers(v, ("max_iterations",), 1, 10_000)
    require_integers(v, ("seed",), 0, 2**63 - 1)
    if not (0 < v["dt"] <= MAX_DT and v["duration"] >= v["dt"]):
        raise ValueError(f"'dt' must lie in (0, {MAX_DT:g}] s and 'duration' be at least one step")
    for name in ("start_hip_deg", "start_knee_deg", "goal_hip_deg", "goal_knee_deg"):
        if not abs(v[name]) <= 360:
            raise ValueError(f"'{name}' must lie within ±360°")
    if v["duration"] / v["dt"] > 5000:
        raise ValueError("at most 5000 steps (duration / dt)")
    steps = v["duration"] / v["dt"]
    if abs(steps - round(steps)) > 1e-6 * steps:
        raise ValueError(f"'duration' must be a whole number of steps of 'dt' (got "
                         f"{steps:.4g} steps)")
    for name in ("P", "R", "G", "P_N_angle", "P_N_rate"):
        if not 0 < v[name] <= MAX_WEIGHT:
            raise ValueError(f"'{name}' must be positive (the weights must be positive definite) "
                             f"and at most {MAX_WEIGHT:g}")
    for name in ("kp_hip", "kp_knee", "kd_hip", "kd_knee", "friction_max"):
        if not 0 <= v[name] <= MAX_MODEL_PARAM:
            raise ValueError(f"'{name}' must lie in [0, {MAX_MODEL_PARAM:g}]")
    if not 0 <= v["mass_error"] < 1:
        raise ValueError("'mass_error' must lie in [0, 1)")


EXPERIMENT = Experiment(
    name="morimoto2003_swing_leg",
    description="Morimoto, Zeglin & Atkeson 2003 Sec. V (Tables VII, VIII): swing-leg "
                "trajectories (15°, 0°) → (−20°, 20°) in 0.3 s by a PD servo, standard DDP and "
                "minimax DDP, run on perturbed legs: terminal deviation and control cost.",
    params=(
        Param("start_hip_deg", 15.0, "initial hip angle θ1", "deg"),
        Param("start_knee_deg", 0.0, "initial knee angle θ2", "deg"),
        Param("goal_hip_deg", -20.0, "terminal hip angle", "deg"),
        Param("goal_knee_deg", 20.0, "terminal knee angle", "deg"),
        Param("duration", 0.3, "length of the movement", "s"),
        Param("dt", 0.001, "control time step", "s"),
        Param("P", 0.1, "state-deviation weight, P = P·I (eq. 13)"),
        Param("R", 10.0, "control weight, R = R·I"),
        Param("P_N_angle", 5000.0, "terminal weight on the angles (eq. 14)"),
        Param("P_N_rate", 10.0, "terminal weight on the rates"),
        Param("G", 20.0, "disturbance weight of minimax DDP, G = G·I (eq. 10)"),
        Param("raise_G", 1, "1: raise G at the steps where the game has no saddle for it "
              "(the last two, by default), as the five-link design does; 0: the paper's G "
              "throughout, which has no saddle here", flag=True),
        Param("second_order", 1, "1: keep the dynamics' second derivatives (eq. 15); 0: iLQR",
              flag=True),
        Param("max_iterations", 100, "DDP iterations at most"),
        Param("kp_hip", 1.0, "PD servo stiffness, hip", "N·m/rad"),
        Param("kp_knee", 0.5, "PD servo stiffness, knee", "N·m/rad"),
        Param("kd_hip", 0.05, "PD servo damping, hip", "N·m·s/rad"),
        Param("kd_knee", 0.02, "PD servo damping, knee", "N·m·s/rad"),
        Param("trials", 10, "perturbed legs each controller runs on (the paper: 10 trials)"),
        Param("mass_error", 0.2, "largest relative error of each link mass"),
        Param("friction_max", 0.02, "largest unmodelled viscous joint friction", "N·m·s/rad"),
        Param("seed", 0, "seed of the perturbations"),
    ),
    run=run,
    check=check,
)
