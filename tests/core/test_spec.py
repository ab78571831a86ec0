"""Job specs to problems: the issue's example, defaults, and every kind of bad input."""

import copy
import math

import pytest

from core.dp.spec import problem_from_spec, result_artifacts, table_bytes
from core.dp.solver import solve

EXAMPLE = {"kind": "dp", "model": {"name": "linear", "params": {"A": [[0, 1], [0, 0]], "B": [[0], [1]]}},
           "grid": {"lower": [-3, -3], "upper": [3, 3], "divisions": [201, 201]},
           "actions": {"lower": [-1], "upper": [1], "divisions": [3]},
           "cost": {"type": "min_time", "target": {"lower": [-0.05, -0.05], "upper": [0.05, 0.05]}},
           "dt": 0.01, "tolerance": 1e-6, "max_iterations": 100000}


def _with(path, value):
    spec = copy.deepcopy(EXAMPLE)
    node = spec
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return spec


def test_the_issue_example_builds_the_expected_problem():
    p = problem_from_spec(EXAMPLE)
    assert p.grid.shape == (201, 201) and p.model.state_dim == 2 and p.min_time
    assert p.actions.table().tolist() == [[-1.0], [0.0], [1.0]]
    assert table_bytes(p) > 201 * 201 * 8


def test_pendulum_angle_wraps_by_default_only_over_a_full_turn():
    spec = {"model": {"name": "pendulum"},
            "grid": {"lower": [-math.pi, -10], "upper": [math.pi, 10], "divisions": [31, 31]},
            "actions": {"lower": [-1.8], "upper": [1.8], "samples": 4, "seed": 1},
            "cost": {"type": "discounted", "gamma": 0.99}}
    assert problem_from_spec(spec).grid.periodic == (True, False)
    spec["grid"]["lower"][0] = -1.0
    assert problem_from_spec(spec).grid.periodic == (False, False)
    # found by probing (2026-12-25): the dashboard's checkbox made a 4.14 rad span periodic,
    # so the angle wrapped there; an axis that is not the model's angle may wrap where it likes
    spec["grid"]["periodic"] = [True, False]
    with pytest.raises(ValueError, match=r"must span one full turn \(upper − lower = 6.283185307\), not 4.141592654"):
        problem_from_spec(spec)
    spec["grid"]["periodic"] = [False, True]
    assert problem_from_spec(spec).grid.periodic == (False, True)


@pytest.mark.parametrize("path,value,message", [
    (("model", "name"), "hexapod", "unknown model"),
    (("grid", "lower"), [3, -3], "lower .* must be below upper"),
    (("grid", "lower"), [-3], "2 values"),
    (("grid", "lower"), [-3, float("nan")], "finite"),
    (("grid", "upper"), [3, "x"], "numbers"),
    (("grid", "divisions"), [1, 201], "divisions"),
    (("grid", "divisions"), [[0] * 7, [0] * 7], "numbers"),
    (("actions", "lower"), [-1, -1], "1 values"),
    (("actions", "lower"), [2], "above upper"),
    (("actions", "divisions"), None, "divisions"),
    (("cost", "type"), "max_fun", "unknown cost type"),
    (("cost", "target", "lower"), [2.99, 2.99], "target"),
    (("cost", "target"), {"lower": [0.011, 0.011], "upper": [0.012, 0.012]}, "no grid point"),
    (("dt",), -0.01, "dt"),
    (("dt",), float("inf"), "finite"),
    (("max_iterations",), 0, "max_iterations"),
])
def test_bad_specs_raise_clear_errors(path, value, message):
    with pytest.raises(ValueError, match=message):
        problem_from_spec(_with(path, value))


def test_discounted_cost_needs_gamma_in_range():
    with pytest.raises(ValueError, match="gamma"):
        problem_from_spec(_with(("cost",), {"type": "discounted", "gamma": 1.0}))


def test_result_artifacts_carry_axes():
    spec = _with(("grid", "divisions"), [21, 21])
    spec["cost"]["target"] = {"lower": [-0.5, -0.5], "upper": [0.5, 0.5]}
    spec["dt"] = 0.1
    problem = problem_from_spec(spec)
    arrays = result_artifacts(problem, solve(problem))
    assert set(arrays) == {"value", "policy", "basin", "time"}
    value, axes, _ = arrays["value"]
    assert value.shape == (21, 21) and [a["divisions"] for a in axes] == [21, 21]
    assert arrays["policy"][0].shape == (21, 21, 1) and arrays["policy"][1][-1]["name"] == "action"
