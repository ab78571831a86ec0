"""Model kernels against their plain-NumPy references, and parameter validation."""

import numpy as np
import pytest

from core.integration import rk4
from core.dp import numpy_reference as ref
from core.models import MODELS, get_model


def _instances():
    yield get_model("pendulum").resolve({"damping": 0.02, "alpha": 3.0})
    rng = np.random.default_rng(0)
    for n, m in [(1, 1), (2, 1), (4, 2), (6, 3)]:
        yield get_model("linear").resolve({"A": rng.standard_normal((n, n)).tolist(),
                                           "B": rng.standard_normal((n, m)).tolist(),
                                           "Q": np.diag(rng.uniform(0.5, 2, n)).tolist()})


@pytest.mark.parametrize("inst", list(_instances()), ids=lambda i: f"{i.name}{i.state_dim}")
def test_dynamics_cost_and_rk4_match_reference(inst):
    rng = np.random.default_rng(1)
    x = rng.uniform(-3, 3, (100, inst.state_dim))
    u = rng.uniform(-2, 2, (100, inst.action_dim))
    f_ref = inst.reference_dynamics(x, u)
    c_ref = inst.reference_cost(x, u)
    x_ref = ref.rk4(inst.reference_dynamics, x, u, 0.01, 3)
    dx = np.empty(inst.state_dim)
    out = np.empty(inst.state_dim)
    scratch = np.empty((5, inst.state_dim))
    for k in range(len(x)):
        inst.dynamics(x[k], u[k], inst.params, dx)
        np.testing.assert_allclose(dx, f_ref[k], rtol=1e-12, atol=1e-12)
        assert inst.running_cost(x[k], u[k], inst.params) == pytest.approx(c_ref[k], rel=1e-12)
        rk4(inst.dynamics, x[k], u[k], inst.params, 0.01, 3, *scratch, out)
        np.testing.assert_allclose(out, x_ref[k], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("inst", list(_instances()), ids=lambda i: f"{i.name}{i.state_dim}")
def test_step_integrates_state_and_cost_like_the_reference(inst):
    rng = np.random.default_rng(2)
    x = rng.uniform(-2, 2, (50, inst.state_dim))
    u = rng.uniform(-1, 1, (50, inst.action_dim))
    dt, substeps = 0.04, 4
    h = dt / substeps
    xs, cost = x, np.zeros(len(x))
    for _ in range(substeps):
        cost += inst.reference_cost(xs, u) * h
        xs = ref.rk4(inst.reference_dynamics, xs, u, h, 1)
    out = np.empty(inst.state_dim)
    work = np.empty((6, inst.state_dim))
    for k in range(len(x)):
        c = inst.step(x[k], u[k], inst.params, dt, substeps, work, out)
        np.testing.assert_allclose(out, xs[k], rtol=1e-12, atol=1e-12)
        assert c == pytest.approx(cost[k], rel=1e-12)


def test_rk4_is_fourth_order_on_the_pendulum():
    inst = get_model("pendulum").resolve({})
    x0 = np.array([[1.0, 0.5]])
    u = np.array([[0.3]])
    fine = ref.rk4(inst.reference_dynamics, x0, u, 1e-4, 2000)
    errors = [np.abs(ref.rk4(inst.reference_dynamics, x0, u, 0.2 / k, k) - fine).max()
              for k in (4, 8)]
    assert 12 < errors[0] / errors[1] < 20  # 2^4 = 16


def test_pendulum_energy_is_conserved_without_torque_or_damping():
    inst = get_model("pendulum").resolve({})
    x = np.array([[2.0, 0.0]])
    u = np.zeros((1, 1))
    end = ref.rk4(inst.reference_dynamics, x, u, 0.001, 5000)
    e = lambda s: 0.5 * 0.0306 * s[:, 1] ** 2 - 0.86 * 9.81 * 0.154 * np.cos(s[:, 0])
    assert e(end)[0] == pytest.approx(e(x)[0], abs=1e-9)


@pytest.mark.parametrize("name,params,message", [
    ("pendulum", {"mass": -1.0}, "positive"),
    ("pendulum", {"wings": 2}, "no parameter"),
    ("pendulum", {"mass": float("inf")}, "finite"),
    # found by probing (2026-12-25): no state has this energy, the recipe still ran
    ("pendulum", {"energy_desired": -1.5}, r"below the least energy a state has, -m g l = -1.299"),
    ("linear", {"A": [[0, 1]]}, "square"),
    ("linear", {"A": [[0] * 7] * 7, "B": [[1]] * 7}, "1 to 6"),
    ("linear", {"B": [[1], [0], [0]]}, r"A. \(2x2\) and .B. \(3x1\) do not match"),
    ("linear", {"Q": [[1, 0, 0]]}, "2x2"),
    ("linear", {"A": "eye"}, "list of numbers"),
])
def test_bad_parameters_are_rejected_with_a_clear_message(name, params, message):
    with pytest.raises(ValueError, match=message):
        get_model(name).resolve(params)


def test_every_model_describes_itself():
    for model in MODELS.values():
        d = model.describe()
        assert d["state_dim"] == len(d["state_names"]) >= 1
        assert d["action_dim"] == len(d["action_names"]) >= 1
        assert {p["name"] for p in d["params"]} == {p.name for p in model.params}


def test_a_count_in_a_message_agrees_with_its_noun():
    """A cancel said "cancelled after 1 iterations"."""
    from core.models.base import counted
    assert [counted(n, "iteration") for n in (0, 1, 2)] == ["0 iterations", "1 iteration",
                                                            "2 iterations"]
