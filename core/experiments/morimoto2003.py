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
the ankle and w1..w4 at the joints (eq. 7, 10). For this model that game has no saddle at most
steps (a disturbance on the light distal links moves the end state more than G charges), so by
default the design raises G where it must (``raise_G``) and reports the raised weights.

Each controller, the DDP ones as their local policies (eq. 2) indexed by the time since the
last strike, then walks the model with unmodelled viscous joint friction (eq. 12, Table III):
none (Table II), the base level (Table IV) and the large level, counting steps before a fall
up to ``max_steps`` (Table V). Costs are (1/N) Σ‖u‖² per step averaged over ``steps`` steps.

Table VI: the minimax design walks under the large friction while RFWR learns the error
dynamics, and minimax DDP is redesigned on the corrected model (``morimoto2003_learning``);
both designs' costs under the large friction. Tables VII and VIII come from the swing-leg
recipe ``morimoto2003_swing_leg`` run with its defaults, so that one job holds every table.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from core.ddp import DDPProblem, solve
from core.ddp.spec import (MAX_WEIGHT, MODELS, control_axes, state_axes, state_units, step_axes,
                           trajectory_artifacts)
from core.ddp.spec import summary as design_summary
from core.experiments import morimoto2003_learning, morimoto2003_swing_leg
from core.experiments.base import (Experiment, ExperimentResult, Stages,
                                   require_integers)
from core.models import five_link
from core.models.base import MAX_MODEL_PARAM, Param
from core.models.five_link.dynamics import com_velocity, step, swing_foot
from core.models.five_link.impact import impact
from core.models.five_link.walker import policy_table

METHODS = ("pd", "ddp", "minimax")
SWEEP_FACTORS = (6.0, 8.0, 9.0, 9.5, 10.0)   # friction over base where Table V is rerun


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


def design(v: dict, p, x_ref, u_init, minimax: bool, x0=None, correction=None,
           should_stop=None):
    """One half-cycle design from ``x0`` (default x^d_0), on F + ``correction`` if given."""
    G = np.diag([v["G_ankle"]] + [v["G_joint"]] * 4) if minimax else np.zeros((0, 0))
    PN = np.diag([v["P_N_angle"]] * 5 + [10.0, 10.0, 10.0, 5.0, 5.0])
    pb = DDPProblem(step, p, v["dt"], x_ref[0] if x0 is None else x0, u_init, x_ref,
                    v["P"] * np.eye(10), v["R"] * np.eye(4), np.zeros((10, 10)), G,
                    feature=forward_speed, S=np.array([[v["S"]]]),
                    feature_ref=np.array([v["v_desired"]]),
                    boundary=periodic_boundary(p, v["P0"], PN), optimise_x0=True,
                    second_order=bool(v["second_order"]),
                    max_iterations=int(v["max_iterations"]), raise_G=minimax and bool(v["raise_G"]),
                    jacobian=five_link.jacobian,
                    **({} if correction is None else {"correction": correction}))
    return solve(pb, should_stop=should_stop)


def _walk(v, p, result, friction, steps, x0):
    """Walk the PD servo (``result`` None) or a design's local policy."""
    policy = None if result is None else policy_table(result.u, result.gains, result.x)
    return five_link.walk(p, steps=steps, dt=v["dt"], friction=friction, x0=x0, policy=policy)


def _walks(v, p, designs, friction, steps, x_ref):
    return {m: _walk(v, p, designs.get(m), friction, steps,
                     designs[m].x[0] if m in designs else x_ref[0]) for m in METHODS}


def _stage_count(v: dict) -> int:
    """nominal, two designs, Tables II, IV, V, the friction sweep, Table VI, the swing leg."""
    return 7 + (len(SWEEP_FACTORS) if v["friction_sweep"] else 0) + (1 if v["swing_leg"] else 0)


def run(v: dict, progress=None, should_stop=None) -> ExperimentResult:
    stages = Stages(_stage_count(v), progress, should_stop)
    with stages.naming_cancels():
        return _run(v, stages, should_stop)


def _run(v: dict, stages: Stages, should_stop) -> ExperimentResult:
    p = five_link.params()
    stages.begin("the PD servo's nominal step")
    x_ref, u_init, pd_walk = nominal(v, p)
    designs = {}
    for m in METHODS[1:]:
        stages.begin(f"the {m} design")
        designs[m] = design(v, p, x_ref, u_init, m == "minimax", should_stop=should_stop)
    base = (v["friction_knee"], v["friction_hip"], v["friction_hip"], v["friction_knee"])
    large = tuple(v["large_factor"] * f for f in base)
    summary = {"nominal": {"samples": len(u_init), "step_s": float(pd_walk["step_durations"][-1]),
                           "speed": float(pd_walk["speed"])}}
    stored = _walk_tables(v, p, designs, x_ref, base, large, stages, summary)
    stages.begin("table6: learning the error model")
    learned, correction, history = _table6(v, p, designs["minimax"], large, summary, should_stop)
    summary["table6_rounds"] = history
    summary["designs"] = {m: design_summary(r) for m, r in {**designs,
                                                             "minimax_learned": learned}.items()}
    artifacts = _artifacts(x_ref, u_init, {**designs, "minimax_learned": learned}, v["dt"])
    artifacts.update(_walk_artifacts(stored, int(v["stored_steps"]), v["dt"]))
    if correction is not None:
        artifacts["minimax_learned_correction"] = _correction_artifact(correction, v["dt"])
    if v["swing_leg"]:
        stages.begin("the swing leg")
        swing = morimoto2003_swing_leg.run(morimoto2003_swing_leg.EXPERIMENT.validate(None),
                                           should_stop=should_stop)
        summary.update({k: swing.summary[k] for k in ("table7", "table8", "table7_sd")})
        summary["swing_leg"] = {k: swing.summary[k] for k in ("diverged", "steps", "designs")}
        artifacts.update({f"swing_{k}": a for k, a in swing.artifacts.items()})
    return ExperimentResult(summary, artifacts)


def _walk_tables(v, p, designs, x_ref, base, large, stages, summary) -> dict:
    """Tables II, IV, V and the friction sweep into ``summary``; returns Table IV's walks."""
    steps, stored = int(v["steps"]), {}
    for key, friction in (("table2", None), ("table4", base)):
        stages.begin(f"the walks of {key}")
        walks = _walks(v, p, designs, friction, steps, x_ref)
        summary[key] = {m: _cost(w, steps) for m, w in walks.items()}
        summary[f"{key}_speed"] = {m: float(w["speed"]) for m, w in walks.items()}
        summary[f"{key}_steps"] = _steps(walks)
        stored = walks if key == "table4" else stored
    stages.begin("the walks of table5")
    summary["table5"] = _steps(_walks(v, p, designs, large, int(v["max_steps"]), x_ref))
    if v["friction_sweep"]:
        summary["table5_by_factor"] = {}
        for f in SWEEP_FACTORS:
            stages.begin(f"the walks at {f} times the base friction")
            summary["table5_by_factor"][str(f)] = _steps(
                _walks(v, p, designs, tuple(f * b for b in base), int(v["max_steps"]), x_ref))
    return stored


def _steps(walks: dict) -> dict:
    """Steps walked before a fall, per controller."""
    return {m: int(w["steps"]) for m, w in walks.items()}


def _table6(v, p, without, friction, summary, should_stop=None):
    """Minimax DDP without and with the error model learned under ``friction`` (Sec. III-C)."""
    def redesign(step_x, u, correction):
        if correction is None:
            return without
        return design(v, p, step_x, u, True, step_x[0], correction, should_stop)

    learned, correction, history = morimoto2003_learning.learn(
        redesign, p, v["dt"], friction, int(v["learning_steps"]), int(v["learning_rounds"]),
        int(v["basis"]))
    steps = int(v["steps"])
    walks = {key: _walk(v, p, r, friction, steps, r.x[0])
             for key, r in (("without", without), ("with", learned))}
    summary["table6"] = {key: _cost(w, steps) for key, w in walks.items()}
    summary["table6_steps"] = {key: int(w["steps"]) for key, w in walks.items()}
    summary["table6_speed"] = {key: float(w["speed"]) for key, w in walks.items()}
    return learned, correction, history


def _correction_artifact(correction: np.ndarray, dt: float) -> tuple:
    """The learned ΔF̂ of eq. (11) the accepted redesign ran on: row i maps (x, u, 1) to the
    state correction at step i, x_{i+1} = F(x_i, u_i, w_i) + C_i (x_i, u_i, 1)."""
    model = MODELS["five_link"]
    terms = list(model.states) + list(model.controls) + ["1"]
    return (correction, step_axes(len(correction), "state", model.states,
                                  state_units(model.states))
            + [{"name": "term", "unit": "", "divisions": len(terms), "labels": terms}],
            {"dt": dt})


def _cost(walk: dict, steps: int):
    """Mean one-step control cost over the steps walked, None if it fell before ``steps``."""
    if walk["steps"] < steps:
        return None
    return float(np.mean(walk["step_costs"]))


def _walk_artifacts(walks: dict, steps: int, dt: float) -> dict:
    """The first ``steps`` steps of each walk: states, torques and the strike events."""
    model, out = MODELS["five_link"], {}
    for m, w in walks.items():
        shown = min(steps, w["steps"])
        end = int(w["strike_samples"][shown - 1]) + 1 if shown else len(w["states"])
        events = np.column_stack([w["strike_samples"], w["step_durations"], w["step_lengths"],
                                  w["step_costs"]])[:shown]
        out[f"walk_{m}_states"] = (w["states"][:end], state_axes(model, end),
                                   {"dt": dt})
        out[f"walk_{m}_torques"] = (w["torques"][:end],
                                    control_axes(model, end), {"dt": dt})
        out[f"walk_{m}_strikes"] = (events, [{"name": "strike", "unit": "", "divisions": shown},
                                             {"name": "event", "unit": "", "divisions": 4,
                                              "labels": ["sample", "duration_s", "length_m",
                                                         "cost"]}], {})
    return out


def _artifacts(x_ref, u_init, designs, dt) -> dict:
    model, timed = MODELS["five_link"], {"dt": dt}
    out = {"nominal_x": (x_ref, state_axes(model, len(x_ref)), timed),
           "nominal_u": (u_init, control_axes(model, len(u_init)), timed)}
    for m, r in designs.items():
        out.update(trajectory_artifacts("five_link", r, dt, f"{m}_"))
    return out


MAX_WALK_STEPS = 100_000     # steps of one walk (Table V's trials: 1000)
MAX_COUNT = 1000             # iterations, receptive fields, steps per learning round
MAX_SPEED = 10.0             # m/s, v_desired: the 0.4 m robot walks at 0.3-0.4 m/s
MIN_DT = 1e-4                # s


def memory(v: dict) -> int:
    """The walks' records held at once: the PD servo's settling walk and Table IV's three
    walks (kept for the artifacts) throughout, and either the three walks of a Table V trial
    or Table VI's learning walks (all of them kept) and its two walks."""
    def walks(count, steps):
        return count * five_link.walk_bytes(int(steps), v["dt"])

    kept = walks(1, v["settle_steps"] + 1) + walks(3, v["steps"])
    trials = walks(3, max(v["steps"], v["max_steps"]))
    learning = walks(v["learning_rounds"] + 1, v["learning_steps"]) + walks(2, v["steps"])
    return kept + max(trials, learning)


def check(v: dict) -> None:
    require_integers(v, ("steps", "max_steps", "settle_steps"), 1, MAX_WALK_STEPS)
    require_integers(v, ("max_iterations", "basis", "learning_steps", "learning_rounds"), 1,
                     MAX_COUNT)
    require_integers(v, ("stored_steps",), 1, MAX_WALK_STEPS)   # 0 had stored whole walks
    if not MIN_DT <= v["dt"] <= 0.005:
        raise ValueError(f"'dt' must lie in [{MIN_DT:g}, 0.005] s (the PD walker falls at "
                         f"coarser steps)")
    for name in ("P", "R", "S", "P0", "P_N_angle", "G_ankle", "G_joint"):
        if not 0 < v[name] <= MAX_WEIGHT:
            raise ValueError(f"'{name}' must be positive (the weights must be definite) and at "
                             f"most {MAX_WEIGHT:g}")
    if not 0 < v["v_desired"] <= MAX_SPEED:
        raise ValueError(f"'v_desired' must lie in (0, {MAX_SPEED:g}] m/s (the walkers walk "
                         f"forward, at 0.3-0.4 m/s)")
    for name in ("friction_hip", "friction_knee"):
        if not 0 <= v[name] <= MAX_MODEL_PARAM:
            raise ValueError(f"'{name}' must lie in [0, {MAX_MODEL_PARAM:g}]")
    if not 1 <= v["large_factor"] <= MAX_MODEL_PARAM:    # 0 had made Table V's friction none
        raise ValueError(f"'large_factor' must lie in [1, {MAX_MODEL_PARAM:g}]: Table III's "
                         f"large friction is the base friction times it")


EXPERIMENT = Experiment(
    name="morimoto2003",
    description="Morimoto, Zeglin & Atkeson 2003, every table: a PD servo, standard DDP and "
                "minimax DDP walking the five-link biped with and without unmodelled joint "
                "friction (II, IV, V), minimax DDP on a learned error model (VI) and the swing "
                "leg (VII, VIII).",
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
        Param("G_ankle", 5.0, "disturbance weight at the ankle (eq. 10, the paper's)"),
        Param("G_joint", 20.0, "disturbance weight at the joints (the paper's)"),
        Param("raise_G", 1, "1: raise G at the steps where the game has no saddle for it "
              "(this model's, at the paper's G); 0: regularise instead, which fails there",
              flag=True),
        Param("second_order", 1, "1: keep the dynamics' second derivatives (eq. 15); 0: iLQR",
              flag=True),
        Param("max_iterations", 20, "DDP iterations (more lower the half-cycle cost further "
              "but reach gaits whose local policies do not hold over many steps)"),
        Param("friction_hip", 0.01, "base viscous friction at the hips (Table III)", "N·m·s/rad"),
        Param("friction_knee", 0.05, "base viscous friction at the knees", "N·m·s/rad"),
        Param("large_factor", 3.0, "large friction over base (Table III: 3)"),
        Param("steps", 100, "steps averaged for Tables II and IV"),
        Param("max_steps", 1000, "steps after which a Table V trial stops"),
        Param("friction_sweep", 1, "1: rerun Table V at 6, 8, 9, 9.5 and 10 times the base "
              "friction", flag=True),
        Param("basis", 20, "RFWR receptive fields N_b along the step (eq. 19, Table VI)"),
        Param("learning_steps", 10, "steps walked under the large friction per learning round"),
        Param("learning_rounds", 3, "design → walk → learn rounds at most (Sec. III-C)"),
        Param("stored_steps", 10, "steps of each base-friction walk kept as artifacts"),
        Param("swing_leg", 1, "1: also run the swing-leg task (Tables VII, VIII) with the "
              "morimoto2003_swing_leg defaults", flag=True),
    ),
    run=run,
    check=check,
    memory=memory,
)
