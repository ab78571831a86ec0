"""From a JSON job spec (plain dicts and lists) to a ``DPProblem``, and from a result to arrays.

Every semantic problem in a spec raises ``ValueError`` with a message a user
can act on; the API turns it into a 422 before anything is stored.
"""

from __future__ import annotations

import math

from core.dp.problem import ActionSet, DiscountedCost, DPProblem, DPResult, MinTimeCost
from core.dp.solver import table_bytes
from core.grid import Grid
from core.models import get_model

__all__ = ["problem_from_spec", "result_artifacts", "table_bytes"]


def _floats(name: str, values, length: int | None = None) -> tuple[float, ...]:
    if not isinstance(values, (list, tuple)):
        raise ValueError(f"{name} must be a list of numbers")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{name} must hold numbers, got {v!r}")
        if not math.isfinite(v):
            raise ValueError(f"{name} must hold finite numbers, got {v!r}")
        out.append(float(v))
    if length is not None and len(out) != length:
        raise ValueError(f"{name} needs {length} values (one per axis), got {len(out)}")
    return tuple(out)


def _grid(spec: dict, model) -> Grid:
    d = model.state_dim
    lower = _floats("grid.lower", spec.get("lower"), d)
    upper = _floats("grid.upper", spec.get("upper"), d)
    divisions = _floats("grid.divisions", spec.get("divisions"), d)
    periodic = spec.get("periodic")
    if periodic is None:
        # A model's angle axis wraps by default only when the grid spans one full turn.
        periodic = [model.periodic[i] and abs(upper[i] - lower[i] - 2 * math.pi) < 1e-6
                    for i in range(d)]
    elif len(periodic) != d or not all(isinstance(p, bool) for p in periodic):
        raise ValueError(f"grid.periodic needs {d} booleans")
    for i in range(d):
        # an axis wraps at upper − lower, and the model's angle turns at 2π
        if periodic[i] and model.periodic[i] and abs(upper[i] - lower[i] - 2 * math.pi) > 1e-6:
            raise ValueError(f"grid.periodic: axis {i} is an angle of the model, which wraps at "
                             f"2π; as a periodic axis it must span one full turn (upper − lower "
                             f"= {2 * math.pi:.10g}), not {upper[i] - lower[i]:.10g}")
    try:
        return Grid(lower, upper, tuple(int(n) if n == int(n) else n for n in divisions),
                    tuple(periodic))
    except ValueError as exc:
        raise ValueError(f"grid: {exc}") from None


def _actions(spec: dict, m: int) -> ActionSet:
    lower = _floats("actions.lower", spec.get("lower"), m)
    upper = _floats("actions.upper", spec.get("upper"), m)
    samples = int(spec.get("samples") or 0)
    divisions = spec.get("divisions")
    if divisions is not None:
        divisions = tuple(int(n) for n in _floats("actions.divisions", divisions, m))
    elif samples == 0:
        raise ValueError("actions need 'divisions' (exhaustive grid) or 'samples' (random)")
    try:
        return ActionSet(lower, upper, divisions, samples, int(spec.get("seed") or 0))
    except ValueError as exc:
        raise ValueError(f"actions: {exc}") from None


def _cost(spec: dict, grid: Grid):
    kind = spec.get("type")
    if kind == "discounted":
        if "gamma" not in spec:
            raise ValueError("a discounted cost needs 'gamma'")
        outside = spec.get("outside_value")
        return DiscountedCost(float(spec["gamma"]), None if outside is None else float(outside))
    if kind == "min_time":
        target = spec.get("target") or {}
        lo = _floats("cost.target.lower", target.get("lower"), grid.ndim)
        hi = _floats("cost.target.upper", target.get("upper"), grid.ndim)
        for i in range(grid.ndim):
            if not lo[i] <= hi[i]:
                raise ValueError(f"cost.target: lower {lo[i]:g} is above upper {hi[i]:g} on "
                                 f"axis {i}")
            if not grid.has_point_in(i, lo[i], hi[i]):
                raise ValueError(f"the target box holds no grid point on axis {i}: "
                                 "enlarge it or refine the grid")
        return MinTimeCost(lo, hi)
    raise ValueError(f"unknown cost type {kind!r}; use 'discounted' or 'min_time'")


def problem_from_spec(spec: dict) -> DPProblem:
    """Build the problem of a ``{"kind": "dp", ...}`` job spec."""
    try:
        return _problem(spec)
    except TypeError as exc:  # a field of the wrong type that got past the schema
        raise ValueError(f"malformed dp spec: {exc}") from None


def _problem(spec: dict) -> DPProblem:
    model_spec = spec.get("model") or {}
    model = get_model(model_spec.get("name")).resolve(model_spec.get("params") or {})
    grid = _grid(spec.get("grid") or {}, model)
    actions = _actions(spec.get("actions") or {}, model.action_dim)
    cost = _cost(spec.get("cost") or {}, grid)
    numbers = {key: _floats(key, [spec[key]])[0] for key in _NUMBERS if key in spec}
    for key in ("substeps", "max_iterations"):
        if key in numbers:
            numbers[key] = int(numbers[key])
    return DPProblem(model=model, grid=grid, actions=actions, cost=cost, **numbers,
                     cache_transitions=spec.get("cache_transitions"))


# DPProblem's numeric fields; those a spec leaves out keep DPProblem's defaults
_NUMBERS = ("dt", "substeps", "tolerance", "max_iterations", "basin_epsilon")


def result_artifacts(problem: DPProblem, result: DPResult) -> dict:
    """The arrays of a solve, each as (array, axes metadata, extra attributes)."""
    model = problem.model
    axes = problem.grid.describe(list(model.state_names), list(model.state_units))
    action_axis = {"name": "action", "unit": "", "labels": list(model.action_names),
                   "units": list(model.action_units), "divisions": model.action_dim}
    out = {
        "value": (result.value, axes, {"quantity": "kruzkov_value" if problem.min_time else "cost_to_go"}),
        "policy": (result.policy, axes + [action_axis], {"quantity": "action"}),
    }
    if problem.min_time:
        out["basin"] = (result.basin, axes, {"quantity": "in_basin",
                                             "epsilon": problem.basin_epsilon})
        out["time"] = (result.time, axes, {"quantity": "time_to_target", "unit": "s"})
    return out

