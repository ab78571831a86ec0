"""A ``pi2`` job spec (JSON) → learning ``Settings``, and a result → summary and named arrays.

    {"kind": "pi2", "scenario": "flat", "model_error": null, "updates": 1500, "seed": 0}

Every other field has the paper's default (``Settings``); ``theta`` (4 rows of L+1 Bezier
coefficients) and ``x0`` (10 numbers) replace eq. (A.1) and Appendix A's start, and
``continue_from`` names an earlier pi2 job whose gait (the Θ it tested) and final x0 this one
starts from (the worker loads them and passes them as ``inputs``). Errors name the field.
"""

from __future__ import annotations

import math

import numpy as np

from core.ddp.spec import TORQUE, state_units, step_axes
from core.models.base import require_integers
from core.models.rabbit import walk as W
from core.pi2 import scenarios as S
from core.pi2.learning import TEST_SECONDS_PER_STEP, LearningResult, Settings, Walks

FIELDS = ("scenario", "model_error", "updates", "rollouts", "steps", "dt", "impact_dt",
          "test_impact_dt", "rho_init", "rho_final", "decay_updates", "v_des", "degree", "theta",
          "x0", "seed", "test_steps", "control_cost", "update_rule", "learned_gait")
STATE_LABELS = tuple(f"q{i}" for i in range(1, 6)) + tuple(f"q{i}_dot" for i in range(1, 6))
JOINTS = ("q1", "q2", "q3", "q4")
# V_zero and CR are in units of ζ = ½σ², σ the angular momentum about the stance foot
ZETA = "kg^2*m^4/s^2"
IMPACT_UNITS = {"time": "s", "z_minus": "rad", "z_plus": "rad", "impulse_tangential": "N*s",
                "impulse_normal": "N*s", "lift_off_tangential": "m/s", "lift_off_normal": "m/s",
                "step_length": "m", "v_zero_minus": ZETA, "v_zero_max": ZETA, "cr": ZETA,
                **{f"post_u{i}": TORQUE for i in range(1, 5)},
                "post_stance_tangential": "N", "post_stance_normal": "N",
                **{f"post_x{i}": unit for i, unit in enumerate(state_units(STATE_LABELS), 1)}}
LIMITS = {"updates": (1, 100_000), "rollouts": (2, 1000), "steps": (1, 100_000),
          "decay_updates": (0, 100_000), "test_steps": (0, 10_000), "degree": (1, 20),
          "seed": (0, 2**63 - 1)}
FINE_STEPS = 1000          # sub-steps of one sample around a strike: dt / impact_dt at most
BOUNDS = {"v_des": 10.0, "rho_init": 1.0, "rho_final": 1.0, "control_cost": 1e6}
MAX_ANGLE = 100.0          # rad (Θ and q of x0) or rad/s (q̇ of x0)


def _source(inputs, spec: dict, key: str) -> str:
    """Where a Θ or x0 came from, when it was ``continue_from``'s."""
    if inputs and spec.get(key) is None:
        return f" (it is job {spec.get('continue_from')}'s, which 'continue_from' names)"
    return ""


def _positive(values: dict, key: str) -> None:
    v = values.get(key)
    if v is not None and not (np.isfinite(v) and v > 0):
        raise ValueError(f"'{key}' must be a positive number (got {v})")


def check_start(spec: dict) -> None:
    """A learning starts from ``continue_from``'s gait and x0, or from 'theta' and 'x0'."""
    if spec.get("continue_from") is not None and (spec.get("theta") is not None
                                                  or spec.get("x0") is not None):
        raise ValueError("'continue_from' starts from that job's gait and x0: leave out "
                         "'theta' and 'x0', or 'continue_from'")


def settings_from_spec(spec: dict, inputs: dict | None = None) -> Settings:
    """Settings of a pi2 spec; ``inputs`` = {"theta": Θ, "x0": x0} of ``continue_from``
    (``continuation``)."""
    check_start(spec)
    values = {k: spec[k] for k in FIELDS if spec.get(k) is not None}
    S.scenario(values.get("scenario", "flat"))
    S.model_error(values.get("model_error"))
    for key, (lo, hi) in LIMITS.items():
        if key in values:
            require_integers(values, (key,), lo, hi)
            values[key] = int(values[key])
    for key in ("dt", "impact_dt", "test_impact_dt", "rho_init", "rho_final", "v_des"):
        _positive(values, key)
    if values.get("control_cost", 0.0) < 0:
        raise ValueError("'control_cost' (λ) must be >= 0")
    for key, most in BOUNDS.items():
        if values.get(key, 0.0) > most:
            raise ValueError(f"'{key}' must be at most {most:g} (got {values[key]})")
    dt = values.get("dt", Settings.dt)
    for key in ("impact_dt", "test_impact_dt"):
        fine = values.get(key, getattr(Settings, key))
        if not dt / FINE_STEPS <= fine <= dt:
            raise ValueError(f"'{key}' must lie in [dt/{FINE_STEPS}, dt] = "
                             f"[{dt / FINE_STEPS:g}, {dt:g}] s (got {fine})")
    if inputs:
        values.setdefault("theta", np.asarray(inputs["theta"]))
        values.setdefault("x0", np.asarray(inputs["x0"]))
    least = S.INITIAL_THETA.shape[1] - 1        # eq. (A.1)'s degree: it can only be raised
    if "theta" not in values and values.get("degree", least) < least:
        raise ValueError(f"'degree' must be at least eq. (A.1)'s {least} when the learning "
                         "starts from it (give 'theta' for a lower degree)")
    if "theta" in values:
        theta = np.asarray(values["theta"], dtype=np.float64)
        lo, hi = LIMITS["degree"]
        if theta.ndim != 2 or theta.shape[0] != 4 or not lo + 1 <= theta.shape[1] <= hi + 1:
            raise ValueError(f"'theta' must be 4 rows (q1..q4) of L+1 Bezier coefficients, "
                             f"L in [{lo}, {hi}] (got shape {theta.shape})"
                             f"{_source(inputs, spec, 'theta')}")
        if "degree" in values and values["degree"] != theta.shape[1] - 1:
            raise ValueError(f"'degree' {values['degree']} does not match 'theta' "
                             f"({theta.shape[1]} coefficients per joint)"
                             f"{_source(inputs, spec, 'theta')}")
        if not np.all(np.abs(theta) <= MAX_ANGLE):
            raise ValueError(f"'theta' must be finite angles within ±{MAX_ANGLE:g} rad"
                             f"{_source(inputs, spec, 'theta')}")
        values["theta"] = theta
    if "x0" in values:
        x0 = np.asarray(values["x0"], dtype=np.float64)
        if x0.shape != (10,):
            raise ValueError(f"'x0' must be 10 numbers (q1..q5, q̇1..q̇5), got shape {x0.shape}"
                             f"{_source(inputs, spec, 'x0')}")
        if not np.all(np.abs(x0) <= MAX_ANGLE):
            raise ValueError(f"'x0' must be finite, within ±{MAX_ANGLE:g} (rad, rad/s)"
                             f"{_source(inputs, spec, 'x0')}")
        values["x0"] = x0
    return Settings(**values)


def record_parts(learning: Settings) -> dict[str, int]:
    """Bytes of the largest arrays of a learning: one update's K walks (states, samples, g̃,
    costs and the projected noise M ε of (K, N, 4, L+1), twice for its temporaries), the
    test walk's records (3 s of samples per strike) and what the learning keeps
    (``result_bytes``)."""
    coefficients = learning.initial_theta().shape[1]
    per_sample = 10 + 8 + coefficients + 2 + 2 * 4 * coefficients
    test_samples = math.ceil(max(1, learning.test_steps) * TEST_SECONDS_PER_STEP / learning.dt)
    return {"rollouts": learning.rollouts * (learning.steps + 1) * per_sample * 8,
            "test": (test_samples + 1) * (10 + 8) * 8 if learning.test_steps > 0 else 0,
            "kept": result_bytes(learning)}


def record_bytes(learning: Settings) -> int:
    """The sum of ``record_parts``."""
    return sum(record_parts(learning).values())


def result_bytes(learning: Settings) -> int:
    """Bytes of what a learning keeps: Θ and the noiseless cost after every update, and each
    update's rollout costs and ρ."""
    coefficients = learning.initial_theta().shape[1]
    return ((learning.updates + 1) * (4 * coefficients + 1)
            + learning.updates * (learning.rollouts + 1)) * 8


def continuation_names(stored) -> list[str]:
    """The artifacts of an earlier job a continuation reads, given the names ``stored``:
    ``gait`` and ``x0`` (jobs stored before there was a ``gait``: ``theta`` and ``x0``)."""
    return ["gait" if "gait" in stored else "theta", "x0"]


def continuation(arrays: dict) -> dict:
    """The ``inputs`` of ``settings_from_spec`` from an earlier job's artifacts: its ``gait``
    (jobs stored before there was one: the last row of ``theta``) and its ``x0``."""
    if "gait" in arrays:
        theta = arrays["gait"]
    else:
        rows = np.asarray(arrays["theta"])
        if rows.ndim != 3 or len(rows) == 0:
            raise ValueError(f"the earlier job's 'theta' artifact has shape {rows.shape}, not "
                             f"(updates + 1, 4, L + 1)")
        theta = rows[-1]
    return {"theta": np.asarray(theta), "x0": np.asarray(arrays["x0"])}


def passing_summary(result: LearningResult) -> dict:
    """learned_gait "passing": whether a Θ passed the test, and the test walks it took."""
    if result.passing is None:
        return {}
    found = result.passing.update is not None
    return {"passing": {"found": found, "tested": result.passing.tested,
                        "wall_s": result.passing.wall_s}}


def summary(result: LearningResult) -> dict:
    s = result.settings
    rollouts = s.updates * (s.rollouts + 1) + 1
    return {**passing_summary(result), "scenario": s.scenario, "model_error": s.model_error,
            "gait": S.gait_of(s.scenario, s.model_error), "updates": s.updates,
            "update_rule": s.update_rule, "learned_gait": s.learned_gait,
            "gait_update": result.gait_update, "cost_gait": result.gait_cost,
            "degree": int(result.thetas.shape[2] - 1), "wall_s": result.wall_s,
            "updates_per_s": s.updates / result.wall_s if result.wall_s > 0 else None,
            "rollouts_per_s": rollouts / result.wall_s if result.wall_s > 0 else None,
            "cost_initial": float(result.curve[0]), "cost_final": float(result.curve[-1]),
            "cost_best": result.best_cost, "best_update": result.best_update,
            "test": result.test}


def walk_artifacts(walks: Walks, dt: float, prefix: str) -> dict:
    """States, torques, contact forces and strikes of the first walk in ``walks``."""
    done, n_imp, outcome = (int(v) for v in walks.done[0])
    timed = {"dt": float(dt)}
    rows = W.recorded(done, outcome)
    smp = walks.samples[0, :rows]
    return {
        f"{prefix}states": (walks.states[0, :done + 1],
                            step_axes(done + 1, "state", STATE_LABELS, state_units(STATE_LABELS)),
                            timed),
        f"{prefix}torques": (smp[:, W.S_U:W.S_U + 4],
                             step_axes(rows, "torque", JOINTS, [TORQUE] * 4), timed),
        f"{prefix}contact_forces": (smp[:, [W.S_FT, W.S_FN]],
                                    step_axes(rows, "force", ("tangential", "normal"), ["N", "N"]),
                                    timed),
        f"{prefix}impacts": (walks.impacts[0, :n_imp],
                             [{"name": "impact", "unit": "", "divisions": n_imp},
                              {"name": "field", "unit": "", "divisions": W.IMPACT_SIZE,
                               "labels": list(W.IMPACT_COLUMNS),
                               "units": [IMPACT_UNITS.get(c, "") for c in W.IMPACT_COLUMNS]}],
                             {}),
    }


def result_artifacts(result: LearningResult, test_walk: Walks | None = None, prefix: str = "") -> dict:
    s = result.settings
    updates = {"name": "update", "unit": "", "divisions": len(result.curve)}
    L1 = result.thetas.shape[2]
    joints = {"name": "joint", "unit": "", "divisions": 4, "labels": list(JOINTS),
              "units": ["rad"] * 4}                 # Bezier coefficients are joint angles
    out = {
        "theta": (result.thetas, [updates, joints,
                                  {"name": "coefficient", "unit": "", "divisions": L1}], {}),
        "learning_curve": (result.curve, [updates], {}),
        "rollout_costs": (result.rollout_costs,
                          [{"name": "update", "unit": "", "divisions": s.updates},
                           {"name": "rollout", "unit": "", "divisions": s.rollouts}],
                          {"first_update": 1}),   # row k: the noisy rollouts of update k + 1
        "rho": (result.rho, [{"name": "update", "unit": "", "divisions": s.updates}],
                {"first_update": 1}),         # ρ[k] drew the noise of update k + 1
        "x0": (result.x0, [{"name": "state", "unit": "", "divisions": 10,
                            "labels": list(STATE_LABELS), "units": state_units(STATE_LABELS)}], {}),
        "gait": (result.gait, [joints, {"name": "coefficient", "unit": "", "divisions": L1}],
                 {"update": result.gait_update}),
    }
    if test_walk is not None:
        out.update(walk_artifacts(test_walk, s.dt, "test_"))
    return {prefix + k: v for k, v in out.items()}


def run(spec: dict, inputs: dict | None = None, progress=None, should_stop=None):
    """Learn, then walk the test phase: (summary, artifacts) of a pi2 job.

    ``progress(update, cost, rho)``; ``should_stop()`` ends the learning with LearningStopped.
    """
    from core.pi2.learning import learn_and_test

    result, walks = learn_and_test(settings_from_spec(spec, inputs), progress, should_stop)
    return summary(result), result_artifacts(result, walks)


def warm_up() -> None:
    """Compile (or load from Numba's cache) every pi2 kernel: the smallest job that runs them
    all, a learning update and a test walk."""
    run({"kind": "pi2", "updates": 1, "rollouts": 2, "steps": 5, "test_steps": 1})


__all__ = ["check_start", "continuation", "continuation_names", "passing_summary", "record_bytes", "record_parts", "result_artifacts", "result_bytes", "run", "settings_from_spec", "summary", "walk_artifacts", "warm_up"]
