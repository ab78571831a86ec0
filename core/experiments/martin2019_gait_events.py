"""Martin 2019, Sec. 3.5.2: discrete gait-event policies on the "ATRIAS-safe" bounds of Table 3.2.

Controls change only at flight apex (FA), the start of single support (SSI) and single-support
apex (SSA), Fig. 3.8: a landing angle at FA, a spring-damper stance leg (k, b) at SSI, and at
SSA the stance leg, the swing leg's landing angle and the landing leg's stiffness. One DP
solve per target (walking, running, both with their overlap, or a custom box) under the
minimum-time cost or an event cost of eq. 3.13–3.16, and a rollout from a chosen gait event.
The artifacts hold the value, time and control tables of every surface and the rollout with
its touchdowns, takeoffs and gait events.
"""

from __future__ import annotations

import numpy as np

from core.biped import Target
from core.biped.gait_events import POLICY_COLUMNS, GaitEventProblem, solve, table_3_2_grids
from core.biped.gait_events.problem import AXES, POLICY_UNITS, UNITS, UNUSED_CONTROLS
from core.biped.gait_events.rollout import EventTables, rollout
from core.experiments import biped_common as bp
from core.experiments.base import Experiment, ExperimentResult, NoCheckpoints
from core.models import smm
from core.models.base import Param
from core.models.smm import event_costs
from core.models.smm.event_map import FA, SSA, SSI, SURFACES

# (name, lower, upper, divisions, unit): Table 3.2 bounds; divisions and apex heights are ours
GRID_AXES = (("apex_z", 0.97, 1.15, 19, "m"), ("alpha_deg", 76.0, 100.0, 25, "deg"),
             ("leg", 0.94, 1.0, 7, "m"), ("x_dot", -0.2, 3.2, 35, "m/s"),
             ("z_dot", -1.2, 0.6, 19, "m/s"))
GAITS = {"walking": (0.92, 1.2, 0.4), "running": (0.95, 3.0, -1.0)}
START_SURFACES = {"flight_apex": FA, "single_start": SSI, "single_apex": SSA}

PARAMS = tuple(
    p for name, lo, hi, n, unit in GRID_AXES for p in (
        Param(f"{name}_low", lo, f"lowest {name} on the gait-event grids", unit),
        Param(f"{name}_high", hi, f"highest {name} on the gait-event grids", unit),
        Param(f"{name}_divisions", n, f"grid points along {name}"))) + (
    Param("mass", 80.0, "point mass m", "kg"),
    Param("leg_length", 1.0, "leg rest length l0", "m"),
    Param("gravity", 9.81, "gravitational acceleration", "m/s²"),
    Param("stiffness_low", 20.0, "softest leg stiffness (Table 3.2)", "m g / l0"),
    Param("stiffness_high", 60.0, "stiffest leg stiffness (Table 3.2)", "m g / l0"),
    Param("damping_low", -10.0, "lowest leg damping b (b < 0 dissipates)", "m g / l0 per m/s"),
    Param("damping_high", 10.0, "highest leg damping b", "m g / l0 per m/s"),
    Param("step", 0.005, "RK4 step between gait events", "s"),
    Param("max_interval", 2.0, "longest time from one gait event to the next", "s"),
    Param("min_leg_length", 0.94, "shortest a stance leg may get between events (Table 3.2's "
          "kinematic limit; 0 checks the bounds at the gait events only)", "m"),
    Param("samples", 4, "random controls per node and improvement sweep"),
    Param("seed", 0, "seed of the random controls"),
    Param("evaluation_sweeps", 10, "policy-evaluation sweeps after each improvement sweep"),
    Param("tolerance", 1e-5, "convergence threshold on a round's mean absolute value change"),
    Param("max_rounds", 300, "limit on improvement sweeps"),
    Param("cost", "time", "minimum time, or the event costs impulse (eq. 3.13), legforce "
          "(3.14) or work (3.15)", choices=tuple(event_costs.KINDS)),
    Param("mu_t", 1.0, "μ_t, the time scale of the discount", "1/s"),
    Param("mu_impulse", 1.6e-6, "μ_impulse of eq. 3.13/3.14 (about 1/(m g · 1 s)²)",
          "1/(N·s)² or 1/N²"),
    Param("mu_x_dot", 1.0, "μ_ẋ, weight of the desired-speed term", "s²/m²"),
    Param("mu_contact", 5.0, "μ_t of eq. 3.16: event costs are divided by μ·t_contact; 0 "
          "turns the normalisation off", "1/s"),
    Param("fail_value", 1.0, "value of leaving the grids or falling"),
    Param("target", "both", "which gait to reach: walking, running (Fig. 3.6/3.7), both "
          "(and their overlap) or custom", choices=("walking", "running", "both", "custom")),
    Param("target_z", 0.95, "custom target height", "m"),
    Param("target_x_dot", 3.0, "custom target forward speed", "m/s"),
    Param("target_z_dot", -1.0, "custom target vertical speed", "m/s"),
    Param("target_tol_z", 0.03, "target box half-width in z", "m"),
    Param("target_tol_x_dot", 0.1, "target box half-width in ẋ", "m/s"),
    Param("target_tol_z_dot", 0.1, "target box half-width in ż", "m/s"),
    Param("start_surface", "flight_apex", "gait event the rollouts start at",
          choices=tuple(START_SURFACES)),
    Param("start_z", 1.05, "rollout start height (single support: leg vertical, l = z)", "m"),
    Param("start_x_dot", 1.0, "rollout start forward speed", "m/s"),
    Param("start_z_dot", 0.0, "rollout start vertical speed (single_start only)", "m/s"),
    Param("rollout_duration", 3.0, "length of each rollout: whole intervals between gait "
          "events, until one ends at or past it", "s"),
)


def targets(v: dict) -> dict[str, Target]:
    tol = (v["target_tol_z"], v["target_tol_x_dot"], v["target_tol_z_dot"])
    if v["target"] == "custom":
        return {"custom": Target(v["target_z"], v["target_x_dot"], v["target_z_dot"], *tol)}
    gaits = GAITS if v["target"] == "both" else {v["target"]: GAITS[v["target"]]}
    return {name: Target(*point, *tol) for name, point in gaits.items()}


def grids(v: dict):
    axis = {}
    for name, *_ in GRID_AXES:
        lo, hi = v[f"{name}_low"], v[f"{name}_high"]
        if not lo < hi:
            raise ValueError(f"'{name}_low' must be below '{name}_high'")
        axis[name] = (lo, hi, int(v[f"{name}_divisions"]))
    return table_3_2_grids(**axis)


def problem(v: dict, target: Target) -> GaitEventProblem:
    weights = event_costs.weights(v["cost"], v["mu_t"], v["mu_impulse"], v["mu_x_dot"],
                                  target.x_dot, v["mu_contact"])
    return GaitEventProblem(
        smm.params(v["mass"], v["leg_length"], v["gravity"]), grids(v), target, weights,
        (v["stiffness_low"], v["stiffness_high"]), (v["damping_low"], v["damping_high"]),
        step=v["step"], max_interval=v["max_interval"], min_leg_length=v["min_leg_length"],
        samples=int(v["samples"]),
        seed=int(v["seed"]), evaluation_sweeps=int(v["evaluation_sweeps"]),
        fail_value=v["fail_value"], tolerance=v["tolerance"], max_rounds=int(v["max_rounds"]))


def start_of(v: dict) -> tuple[int, np.ndarray]:
    q = START_SURFACES[v["start_surface"]]
    if q == FA:
        return q, np.array([v["start_z"], v["start_x_dot"]])
    e = [np.pi / 2, v["start_z"], v["start_x_dot"]] + ([v["start_z_dot"]] if q == SSI else [])
    return q, np.array(e)


def check(v: dict) -> None:
    bp.require_counts(v, GRID_AXES, grids)
    first, *_ = [problem(v, target) for target in targets(v).values()]  # each checks its own
    q, e = start_of(v)
    g = first.grids[q]
    if np.any(e < np.array(g.lower) - 1e-12) or np.any(e > np.array(g.upper) + 1e-12):
        raise ValueError(f"the rollout start {e.round(4).tolist()} lies outside the "
                         f"{SURFACES[q]} grid")


def memory(v: dict) -> int:
    one = problem(v, next(iter(targets(v).values())))
    results_per_state = 4 + 16 + 1 + 4  # value, policy, basin, time
    return one.table_bytes() + (len(targets(v)) - 1) * results_per_state * one.size


def _axes(p: GaitEventProblem, q: int) -> list[dict]:
    return p.grids[q].describe(list(AXES[q]), list(UNITS[q]))


def _tables(gait: str, p: GaitEventProblem, result) -> dict:
    out = {}
    for q, surface in enumerate(SURFACES):
        axes = _axes(p, q)
        controls = {"name": "control", "unit": "", "divisions": len(POLICY_COLUMNS),
                    "labels": list(POLICY_COLUMNS), "units": list(POLICY_UNITS),
                    "unused": list(UNUSED_CONTROLS[q])}
        out[f"{gait}_value_{surface}"] = (result.value[q], axes, {"quantity": "value",
                                                                 "target": gait})
        out[f"{gait}_policy_{surface}"] = (result.policy[q], axes + [controls],
                                           {"quantity": "control"})
        if result.time is not None:
            out[f"{gait}_time_{surface}"] = (result.time[q], axes,
                                             {"quantity": "time_to_target", "unit": "s"})
    return out


def _rollout_artifacts(name: str, r) -> dict:
    out = bp.rollout_artifacts(name, r)
    axes = [{"name": "event", "unit": "", "divisions": len(r.gait_events)},
            {"name": "field", "unit": "", "divisions": 2,
             "labels": ["time", "surface (0 FA, 1 SSI, 2 SSA)"]}]
    out[f"{name}_gait_events"] = (r.gait_events, axes, {})
    return out


def run(v: dict, progress=None, should_stop=None, checkpoints=None) -> ExperimentResult:
    checkpoints = checkpoints or NoCheckpoints(progress)
    problems = {gait: problem(v, t) for gait, t in targets(v).items()}
    first = next(iter(problems.values()))
    summary = {"states": first.size, "states_per_surface": dict(zip(SURFACES, first.sizes))}
    artifacts, basins = {}, {}
    q, e = start_of(v)
    for gait, p in problems.items():
        initial, start = checkpoints.resume(gait, p.size)
        result = solve(p, progress=checkpoints.progress(gait), should_stop=should_stop,
                       initial=initial, start_round=start)
        summary[gait] = {**bp.solve_summary(p, result),
                         "resumed_from": start if initial is not None else None}
        artifacts.update(_tables(gait, p, result))
        basins[gait] = np.concatenate([b.ravel() for b in result.basin]).astype(bool)
        r = rollout(EventTables.from_result(p, result), q, e, duration=v["rollout_duration"])
        summary[gait]["rollout"] = r.summary()
        artifacts.update(_rollout_artifacts(f"{gait}_rollout", r))
    if len(basins) == 2:
        overlap, union = basins["walking"] & basins["running"], basins["walking"] | basins["running"]
        summary.update({"walking_basin_states": int(basins["walking"].sum()),
                        "running_basin_states": int(basins["running"].sum()),
                        "overlap_states": int(overlap.sum()),
                        "overlap_fraction": float(overlap.sum() / max(union.sum(), 1))})
    return ExperimentResult(summary, artifacts)


EXPERIMENT = Experiment(
    name="martin2019_gait_events",
    description="Martin 2019 Sec. 3.5.2: discrete gait-event policies (controls only at flight "
                "apex, start of single support and single-support apex, Fig. 3.8) of the "
                "spring-damper biped on the ATRIAS-safe bounds of Table 3.2, for minimum time "
                "or the event costs of eq. 3.13-3.16, with basins and rollouts.",
    params=PARAMS,
    run=run,
    check=check,
    resumable=True,
    memory=memory,
)
