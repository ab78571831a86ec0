"""Morimoto, Zeglin and Atkeson 2003, Sec. III–IV (Tables II, IV, V): robust biped walking.

The hand-tuned PD servo walker of ``core.models.five_link.walker`` settles into a gait; one of
its steps, heel strike to heel strike, is the nominal trajectory x^d and the initial controls.
Standard DDP and minimax DDP then optimise one half cycle with the cost of eq. (9)
(P = 0.25 I, R = 3 I, S = 0.3 on the centre-of-mass velocity, v^d = 0.4 m/s) and the periodic
penalty of Appendix B with x0 free:

    Φ_p(x0, x_N) = P0 h(x0)² + (Δ(x_N) − x0)ᵀ P_N (Δ(x_N) − x0)

where h is the swing-foot height and Δ the heel-strike impact with the exchange of legs. The
paper writes the periodic term as x_N − H(x0); Δ(x_N) − x0 states the same condition (the
state after the strike is the step's start) without inverting the impact, which is not
invertible in the velocities. Minimax DDP adds −wᵀGw with G = diag(5, 20, 20, 20, 20), w0 at
the ankle and w1..w4 at the joints (eq. 7, 10).

Each controller, the DDP ones as their local policies (eq. 2) indexed by the time since the
last strike, then walks the model with unmodelled viscous joint friction (eq. 12, Table III):
none (Table II), the base level (Table IV) and the large level, counting steps before a fall
up to ``max_steps`` (Table V). Costs are (1/N) Σ‖u‖² per step averaged over ``steps`` steps.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from core.ddp import DDPProblem, solve
from core.ddp.spec import MODELS, step_axes, trajectory_artifacts
from core.experiments.base import Experiment, ExperimentResult, require_integers
from core.models import five_link
from core.models.base import Param
from core.models.five_link.dynamics import com_velocity, step, swing_foot
from core.models.five_link.impact import impact
from core.models.five_link.walker import policy_table

METHODS = ("pd", "ddp", "minimax")


@njit(cache=True, error_model="numpy")
def forward_speed(x, p, out):
    """φ(x) of eq. (9): the centre of mass's forward velocity."""
    out[0] = com_velocity(x, p)[0]


def _central(f, x, h=1e-6):
    cols = []
    for j in range(len(x)):
        e = np.zeros_like(x)
        e[j] = h * max(1.0, abs(x[j]))
        cols.append((f(x + e) - f(x - e)) / (2 * e[j]))
    return np.array(cols).T


def periodic_boundary(p, P0, PN):
    """Φ_p(x0, x_N) with its gradients and Gauss–Newton Hessians in x_N and x0."""
    def strike(x):
        out = np.empty(10)
        impact(x, p, out)
        return out

    def height(x):
        return np.array([swing_foot(x, p)[1]])

    def terms(x0, xN):
        e, h = strike(xN) - x0, height(x0)
        j_strike, j_height = _central(strike, xN), _central(height, x0)
        cost = float(P0 * h @ h + e @ PN @ e)
        return (cost, 2 * j_strike.T @ PN @ e, 2 * j_strike.T @ PN @ j_strike,
                2 * P0 * j_height.T @ h - 2 * PN @ e, 2 * P0 * j_height.T @ j_height + 2 * PN)
    return terms


def nominal(v: dict, p: np.ndarray):
    """A settled step of the PD walker: (x^d (N + 1, 10), u (N, 4), the PD walk)."""
    walk = five_link.walk(p, steps=int(v["settle_steps"]) + 1, dt=v["dt"])
    if walk["fell"]:
        raise ValueError("the PD walker falls before settling; its gait cannot be the nominal")
    a, b = walk["strike_samples"][-2], walk["strike_samples"][-1]
    return walk["states"][a:b].copy(), walk["torques"][a:b - 1].copy(), walk


def design(v: dict, p, x_ref, u_init, minimax: bool):
    G = np.diag([v["G_ankle"]] + [v["G_joint"]] * 4) if minimax else np.zeros((0, 0))
    PN = np.diag([v["P_N_angle"]] * 5 + [10.0, 10.0, 10.0, 5.0, 5.0])
    pb = DDPProblem(step, p, v["dt"], x_ref[0], u_init, x_ref, v["P"] * np.eye(10),
                    v["R"] * np.eye(4), np.zeros((10, 10)), G, feature=forward_speed,
                    S=np.array([[v["S"]]]), feature_ref=np.array([v["v_desired"]]),
                    boundary=periodic_boundary(p, v["P0"], PN), optimise_x0=True,
                    second_order=bool(v["second_order"]),
                    max_iterations=int(v["max_iterations"]))
    return solve(pb)


def _walks(v, p, designs, friction, steps, x0s):
    out = {}
    for m in METHODS:
        policy = None if m == "pd" else policy_table(designs[m].u, designs[m].gains,
                                                     designs[m].x)
        out[m] = five_link.walk(p, steps=steps, dt=v["dt"], friction=friction, x0=x0s[m],
                                policy=policy)
    return out


def run(v: dict, progress=None, should_stop=None) -> ExperimentResult:
    p = five_link.params()
    x_ref, u_init, pd_walk = nominal(v, p)
    designs = {m: design(v, p, x_ref, u_init, m == "minimax") for m in METHODS[1:]}
    x0s = {"pd": x_ref[0], **{m: r.x[0] for m, r in designs.items()}}
    base = (v["friction_knee"], v["friction_hip"], v["friction_hip"], v["friction_knee"])
    large = tuple(v["large_factor"] * f for f in base)
    steps = int(v["steps"])
    summary = {"nominal": {"samples": len(u_init), "step_s": float(pd_walk["step_durations"][-1]),
                           "speed": float(pd_walk["speed"])}}
    for key, friction in (("table2", None), ("table4", base)):
        walks = _walks(v, p, designs, friction, steps, x0s)
        summary[key] = {m: _cost(w, steps) for m, w in walks.items()}
        summary[f"{key}_speed"] = {m: float(w["speed"]) for m, w in walks.items()}
        summary[f"{key}_steps"] = {m: int(w["steps"]) for m, w in walks.items()}
    falls = _walks(v, p, designs, large, int(v["max_steps"]), x0s)
    summary["table5"] = {m: int(w["steps"]) for m, w in falls.items()}
    summary["designs"] = {m: {"iterations": r.iterations, "converged": r.converged,
                              "cost_initial": r.costs[0], "cost_final": r.costs[-1],
                              "ms_per_iteration": 1e3 * r.wall_s / max(r.iterations, 1)}
                          for m, r in designs.items()}
    return ExperimentResult(summary, _artifacts(x_ref, u_init, designs))


def _cost(walk: dict, steps: int):
    """Mean one-step control cost over the steps walked, None if it fell before ``steps``."""
    if walk["steps"] < steps:
        return None
    return float(np.mean(walk["step_costs"]))


def _artifacts(x_ref, u_init, designs) -> dict:
    model = MODELS["five_link"]
    out = {"nominal_x": (x_ref, step_axes(len(x_ref), "state", model.states), {}),
           "nominal_u": (u_init, step_axes(len(u_init), "control", model.controls), {})}
    for m, r in designs.items():
        out.update(trajectory_artifacts("five_link", r, f"{m}_"))
    return out


def check(v: dict) -> None:
    require_integers(v, ("steps", "max_steps", "settle_steps", "max_iterations"), 1)
    if not 0 < v["dt"] <= 0.005:
        raise ValueError("'dt' must lie in (0, 0.005] s (the PD walker falls at coarser steps)")
    for name in ("P", "R", "S", "P0", "P_N_angle", "G_ankle", "G_joint"):
        if not v[name] > 0:
            raise ValueError(f"'{name}' must be positive (the weights must be definite)")
    for name in ("friction_hip", "friction_knee", "large_factor"):
        if v[name] < 0:
            raise ValueError(f"'{name}' must be >= 0")


EXPERIMENT = Experiment(
    name="morimoto2003",
    description="Morimoto, Zeglin & Atkeson 2003 Sec. III-IV (Tables II, IV, V): a PD servo, "
                "standard DDP and minimax DDP walking the five-link biped, with and without "
                "unmodelled joint friction.",
    params=(
        Param("dt", 0.002, "control and integration time step", "s"),
        Param("settle_steps", 20, "PD steps walked before the nominal step is taken"),
        Param("P", 0.25, "state-deviation weight, P = P·I (eq. 9)"),
        Param("R", 3.0, "control weight, R = R·I"),
        Param("S", 0.3, "centre-of-mass velocity weight"),
        Param("v_desired", 0.4, "desired centre-of-mass velocity v^d", "m/s"),
        Param("P0", 1e6, "swing-foot height penalty at x0 (eq. 17)"),
        Param("P_N_angle", 1e4, "periodicity weight on the angles (eq. 18; rates: 10, 10, 10, "
              "5, 5)"),
        Param("G_ankle", 500.0, "disturbance weight at the ankle (eq. 10; the paper: 5, which "
              "leaves this model's game without a saddle)"),
        Param("G_joint", 2000.0, "disturbance weight at the joints (the paper: 20)"),
        Param("second_order", 1, "1: keep the dynamics' second derivatives (eq. 15); 0: iLQR"),
        Param("max_iterations", 20, "DDP iterations (more lower the half-cycle cost further "
              "but reach gaits whose local policies do not hold over many steps)"),
        Param("friction_hip", 0.01, "base viscous friction at the hips (Table III)", "N·m·s/rad"),
        Param("friction_knee", 0.05, "base viscous friction at the knees", "N·m·s/rad"),
        Param("large_factor", 3.0, "large friction over base (Table III: 3)"),
        Param("steps", 100, "steps averaged for Tables II and IV"),
        Param("max_steps", 1000, "steps after which a Table V trial stops"),
    ),
    run=run,
    check=check,
)
