"""A ``ddp`` job spec (JSON) → ``DDPProblem``, and a result → named arrays with axes.

    {"kind": "ddp", "model": "swing_leg", "params": {...}, "method": "minimax",
     "dt": 0.001, "steps": 300, "x0": [...], "x_goal": [...],
     "P": [0.1, 0.1, 0.1, 0.1], "R": [10, 10], "P_N": [5000, 5000, 10, 10], "G": [20, 20]}

Weights are diagonals (a list of n numbers) or full matrices (n lists of n). Without
``x_ref`` the nominal trajectory runs linearly from x0 to x_goal; without ``u_init`` the
controls start at zero. Errors name the field.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Callable

import numpy as np

from core.ddp.problem import DDPProblem
from core.ddp.solver import DDPResult
from core.models import five_link, swing_leg
from core.models.base import check_params, short


@dataclass(frozen=True)
class DDPModel:
    step: Callable
    params: Callable[..., np.ndarray]
    states: tuple[str, ...]
    controls: tuple[str, ...]
    disturbances: tuple[str, ...]
    jacobian: Callable | None = None      # analytic F_v, where the model has one


MODELS = {
    "swing_leg": DDPModel(swing_leg.step, swing_leg.params,
                          ("theta1", "theta2", "theta1_dot", "theta2_dot"), ("hip", "knee"),
                          ("hip", "knee"), swing_leg.jacobian),
    "five_link": DDPModel(five_link.step, five_link.params,
                          tuple(f"q{i}" for i in range(1, 6)) + tuple(f"q{i}_dot" for i in range(1, 6)),
                          ("knee_stance", "hip_stance", "hip_swing", "knee_swing"),
                          ("ankle", "knee_stance", "hip_stance", "hip_swing", "knee_swing"),
                          five_link.jacobian),
}
MAX_STEPS = 20_000
MAX_DT = 1.0           # s
MAX_STATE = 1e3        # rad or rad/s: a state beyond it is a typo, and only overflows the model
MAX_WEIGHT = 1e12      # entries of P, R, P_N, G (and u_init): larger ones overflow the costs


def _model(spec: dict) -> DDPModel:
    name = spec.get("model")
    if name not in MODELS:
        raise ValueError(f"unknown DDP model {name!r}; known: {sorted(MODELS)}")
    return MODELS[name]


def _numbers(spec: dict, key: str, bound: float) -> np.ndarray:
    """spec[key] as a float array, with an error naming the field for ragged lists, text or
    entries beyond ±``bound`` (which only overflow inside the solve)."""
    try:
        value = np.asarray(spec[key], dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"'{key}' must be a regular (not ragged) list of numbers, got "
                         f"{short(spec[key])}") from None
    if not np.all(np.abs(value) <= bound):
        raise ValueError(f"'{key}' must hold finite numbers within ±{bound:g}")
    return value


def param_defaults(model: DDPModel) -> dict:
    """The model's parameter names and defaults (its ``params`` function's signature)."""
    return {k: v.default for k, v in inspect.signature(model.params).parameters.items()}


def model_params(model: DDPModel, spec: dict) -> np.ndarray:
    """The model's packed parameters from spec["params"], each checked to be a number (or a
    list of numbers where the model's default is a list) before the model's own checks."""
    given = spec.get("params") or {}
    check_params(spec["model"], given, param_defaults(model))
    try:
        return model.params(**given)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bad model params for {spec['model']}: {exc}") from None


def _weight(spec: dict, key: str, size: int) -> np.ndarray:
    value = _numbers(spec, key, MAX_WEIGHT)
    if value.ndim == 1:
        if value.shape != (size,):
            raise ValueError(f"'{key}' needs {size} diagonal entries (got {value.shape[0]})")
        return np.diag(value)
    if value.shape != (size, size):
        raise ValueError(f"'{key}' must be {size} numbers or a {size}×{size} matrix "
                         f"(got shape {value.shape})")
    return value


def _vector(spec: dict, key: str, size: int) -> np.ndarray:
    value = _numbers(spec, key, MAX_STATE)
    if value.shape != (size,):
        raise ValueError(f"'{key}' needs {size} numbers, the model's state (got shape "
                         f"{value.shape})")
    return value


def _array(spec: dict, key: str, shape: tuple[int, int], bound: float) -> np.ndarray:
    value = _numbers(spec, key, bound)
    if value.shape != shape:
        raise ValueError(f"'{key}' must have shape {shape} (got {value.shape})")
    return value


def problem_from_spec(spec: dict) -> DDPProblem:
    """Build the problem; ValueError with the field's name for anything that does not fit."""
    model = _model(spec)
    params = model_params(model, spec)
    n, m, k = len(model.states), len(model.controls), len(model.disturbances)
    steps = int(spec["steps"])
    if not 1 <= steps <= MAX_STEPS:
        raise ValueError(f"'steps' must lie in [1, {MAX_STEPS}]")
    if not 0 < spec["dt"] <= MAX_DT:
        raise ValueError(f"'dt' must lie in (0, {MAX_DT:g}] s")
    if spec.get("x_goal") is not None and spec.get("x_ref") is not None:
        raise ValueError("give 'x_goal' (a straight reference to it) or 'x_ref', not both")
    minimax = spec.get("method", "ddp") == "minimax"
    if not minimax and spec.get("G") is not None:
        raise ValueError("'G' weighs the disturbance of minimax DDP: leave it out, or set "
                         "'method' to \"minimax\"")
    x0 = _vector(spec, "x0", n)
    goal = _vector(spec, "x_goal", n) if spec.get("x_goal") is not None else x0
    if spec.get("x_ref") is not None:
        x_ref = _array(spec, "x_ref", (steps + 1, n), MAX_STATE)
    else:
        x_ref = x0 + (goal - x0) * np.linspace(0.0, 1.0, steps + 1)[:, None]
    u_init = (_array(spec, "u_init", (steps, m), MAX_WEIGHT) if spec.get("u_init") is not None
              else np.zeros((steps, m)))
    if minimax and spec.get("G") is None:
        raise ValueError("minimax DDP needs the disturbance weight 'G'")
    G = _weight(spec, "G", k) if minimax else np.zeros((0, 0))
    return DDPProblem(model.step, params, float(spec["dt"]), x0, u_init, x_ref,
                      _weight(spec, "P", n), _weight(spec, "R", m), _weight(spec, "P_N", n), G,
                      second_order=bool(spec.get("second_order", True)),
                      raise_G=bool(spec.get("raise_G", False)),
                      max_iterations=int(spec.get("max_iterations", 100)),
                      tolerance=float(spec.get("tolerance", 1e-7)), jacobian=model.jacobian)


def warm_up() -> None:
    """Compile (or load from Numba's cache) the DDP kernels with each model's step and
    Jacobian: a two-step design per model, method and order, so that a worker's first ddp
    job does not pay for it (and report it in its timings)."""
    from core.ddp.solver import solve

    for name, model in MODELS.items():
        n, m, k = len(model.states), len(model.controls), len(model.disturbances)
        for method in ("ddp", "minimax"):
            for second_order in (True, False):
                spec = {"model": name, "method": method, "second_order": second_order,
                        "steps": 2, "dt": 0.001, "x0": [0.0] * n, "P": [1.0] * n,
                        "R": [1.0] * m, "P_N": [1.0] * n, "max_iterations": 1,
                        **({"G": [100.0] * k, "raise_G": True} if method == "minimax" else {})}
                solve(problem_from_spec(spec))


def step_axes(rows: int, name: str, labels, units=None) -> list[dict]:
    """Axes of a (rows, len(labels)) array along a trajectory; ``units``, one per label, are
    those of each column's values (as a policy's action axis gives them)."""
    column = {"name": name, "unit": "", "divisions": len(labels), "labels": list(labels)}
    return [{"name": "step", "unit": "", "divisions": rows},
            {**column, **({"units": list(units)} if units is not None else {})}]


def state_units(names) -> list[str]:
    """Joint angles and their rates: the states of the DDP and RABBIT models."""
    return ["rad/s" if n.endswith("_dot") else "rad" for n in names]


TORQUE = "N*m"


def describe_models() -> list[dict]:
    """The ``ddp`` job's models: states (with units), controls, disturbances, parameters."""
    return [{"name": name, "states": list(m.states), "state_units": state_units(m.states),
             "controls": list(m.controls), "disturbances": list(m.disturbances),
             "params": param_defaults(m),
             "analytic_jacobian": m.jacobian is not None} for name, m in MODELS.items()]


def state_axes(model: DDPModel, rows: int) -> list[dict]:
    """Axes of a model's states along a trajectory."""
    return step_axes(rows, "state", model.states, state_units(model.states))


def control_axes(model: DDPModel, rows: int) -> list[dict]:
    """Axes of a model's joint torques along a trajectory."""
    return step_axes(rows, "control", model.controls, [TORQUE] * len(model.controls))


def trajectory_artifacts(model_name: str, result: DDPResult, dt: float, prefix: str = "") -> dict:
    """name -> (array, axes, attributes) of one design, each name led by ``prefix``; the
    tables along the trajectory carry their time step ``dt``."""
    model = MODELS[model_name]
    steps = len(result.u)
    timed = {"dt": float(dt)}
    state = {"name": "state", "unit": "", "divisions": len(model.states),
             "labels": list(model.states)}
    out = {"x": (result.x, state_axes(model, steps + 1), timed),
           "u": (result.u, control_axes(model, steps), timed),
           "gains": (result.gains, step_axes(steps, "control", model.controls) + [state], timed),
           "value_x": (result.value_x, step_axes(steps + 1, "state", model.states),
                       {**timed, "quantity": "value_gradient"}),
           "value_xx": (result.value_xx, step_axes(steps + 1, "state", model.states)
                        + [{**state, "name": "state_column"}], timed),
           "costs": (np.asarray(result.costs), [{"name": "iteration", "unit": "",
                                                 "divisions": len(result.costs)}], {})}
    if result.w.size:
        out["w"] = (result.w, step_axes(steps, "disturbance", model.disturbances,
                                        [TORQUE] * len(model.disturbances)), timed)
        out["disturbance_gains"] = (result.disturbance_gains,
                                    step_axes(steps, "disturbance", model.disturbances) + [state],
                                    timed)
    if result.weight_raise.any():              # raise_G raised G_i = G + ν_i I somewhere
        out["weight_raise"] = (result.weight_raise,
                               [{"name": "step", "unit": "", "divisions": steps}], timed)
    return {prefix + name: value for name, value in out.items()}


def result_artifacts(spec: dict, result: DDPResult) -> dict:
    """The arrays a ``ddp`` job stores."""
    _model(spec)
    return trajectory_artifacts(spec["model"], result, spec["dt"])


def summary(result: DDPResult) -> dict:
    return {"iterations": result.iterations, "converged": bool(result.converged),
            "accepted_iterations": len(result.costs) - 1, "stop": result.stop,
            "cost_initial": result.costs[0], "cost_final": result.costs[-1],
            "wall_s": result.wall_s, "ms_per_iteration": 1e3 * result.wall_s / max(result.iterations, 1),
            **(result.raise_summary() if result.w.size else {}),
            **{k: round(v, 4) for k, v in result.timings.items()}}


__all__ = ["MODELS", "TORQUE", "control_axes", "describe_models", "model_params",
           "param_defaults", "problem_from_spec", "result_artifacts", "state_axes", "state_units", "step_axes",
           "summary", "trajectory_artifacts"]
