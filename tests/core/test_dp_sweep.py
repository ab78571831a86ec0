"""One value-iteration sweep of the Numba kernels against the NumPy reference."""

import numpy as np
import pytest

from core.dp import kernels, numpy_reference as ref
from core.dp.problem import ActionSet, DiscountedCost, DPProblem, MinTimeCost
from core.dp.solver import target_mask
from core.grid import Grid
from core.models import get_model


def _problems():
    pend = get_model("pendulum").resolve({"damping": 0.01})
    pgrid = Grid.create([-np.pi, -6], [np.pi, 6], [17, 13], [True, False])
    torques = ActionSet((-1.8,), (1.8,), (5,))
    yield "pendulum-discounted-clamp", DPProblem(pend, pgrid, torques, DiscountedCost(0.97), dt=0.05, substeps=2)
    yield "pendulum-discounted-outside", DPProblem(pend, pgrid, torques, DiscountedCost(0.9, 50.0), dt=0.05)
    rng = np.random.default_rng(3)
    lin3 = get_model("linear").resolve({"A": (rng.standard_normal((3, 3)) * 0.5).tolist(),
                                        "B": rng.standard_normal((3, 2)).tolist()})
    g3 = Grid.create([-1, -1, -1], [1, 1, 1], [7, 6, 5])
    acts = ActionSet((-1.0, -0.5), (1.0, 0.5), (3, 2))
    yield "linear3-min-time", DPProblem(lin3, g3, acts, MinTimeCost((-0.4,) * 3, (0.4,) * 3), dt=0.1)
    yield "linear3-discounted", DPProblem(lin3, g3, acts, DiscountedCost(0.95, 10.0), dt=0.1)


def _random_value(problem, rng):
    v = rng.uniform(0, 1, problem.grid.size).astype(np.float32)
    if problem.min_time:
        v[target_mask(problem.grid, problem.cost) == 1] = 0.0
    return v


@pytest.mark.parametrize("cached", [True, False])
@pytest.mark.parametrize("name,problem", list(_problems()), ids=lambda p: p if isinstance(p, str) else "")
def test_exhaustive_sweep_matches_reference(name, problem, cached):
    rng = np.random.default_rng(7)
    value = _random_value(problem, rng)
    table = problem.actions.table()
    expected, choice, expected_residual = ref.sweep(problem, value, table)

    grid, model = problem.grid, problem.model
    lower, spacing, n, periodic, strides = grid.kernel_arrays()
    min_time, gamma, outside, clamp = problem.backup_constants()
    target = target_mask(grid, problem.cost)
    new = np.empty_like(value)
    policy = np.zeros((grid.size, model.action_dim), dtype=np.float32)
    if cached:
        positions = np.empty((grid.size, len(table), grid.ndim), dtype=np.float32)
        costs = np.empty((grid.size, len(table)), dtype=np.float32)
        half = grid.size // 2  # filled in two blocks, as the solver does
        for first, last in ((0, half), (half, grid.size)):
            kernels.fill_transitions(model.step, model.params, lower,
                                     spacing, n, periodic, table, problem.dt, problem.substeps,
                                     clamp, positions, costs, first, last, 5)
        residual = kernels.sweep_cached(value, new, policy, positions, costs, table, n, periodic,
                                        strides, min_time, gamma, outside, target, problem.dt, 5)
    else:
        residual = kernels.sweep(value, new, policy, model.step, model.params, lower, spacing, n, periodic, strides, table,
                                 np.asarray(problem.actions.lower), np.asarray(problem.actions.upper),
                                 0, 0, 0, min_time, gamma, outside, clamp, target, problem.dt,
                                 problem.substeps, 5)
    np.testing.assert_allclose(new, expected, rtol=2e-5, atol=2e-5)
    assert residual == pytest.approx(expected_residual, rel=1e-4, abs=1e-5)
    # where the best action is clear-cut, both pick the same one
    q = ref.backups(problem, value, table)
    q.sort(axis=1)
    clear = ((q[:, 1] - q[:, 0]) > 1e-3) & (target == 0)  # no action is chosen on the target
    assert clear.mean() > 0.3
    np.testing.assert_allclose(policy[clear], table[choice][clear], atol=1e-6)


def test_random_sampling_sweep_matches_reference_with_the_same_draws():
    inst = get_model("pendulum").resolve({})
    grid = Grid.create([-np.pi, -6], [np.pi, 6], [11, 9], [True, False])
    actions = ActionSet((-1.8,), (1.8,), samples=3, seed=42)
    problem = DPProblem(inst, grid, actions, DiscountedCost(0.95), dt=0.05)
    rng = np.random.default_rng(0)
    value = _random_value(problem, rng)
    held = rng.uniform(-1.8, 1.8, (grid.size, 1)).astype(np.float32)
    iteration = 5
    draws = np.array([[kernels.uniform(42, iteration, s, k) for k in range(1, 4)]
                      for s in range(grid.size)])
    candidates = np.concatenate([held[:, None, :].astype(np.float64),
                                 (-1.8 + 3.6 * draws)[:, :, None]], axis=1)
    expected, choice, _ = ref.sweep(problem, value, candidates)

    lower, spacing, n, periodic, strides = grid.kernel_arrays()
    new = np.empty_like(value)
    policy = held.copy()
    kernels.sweep(value, new, policy, inst.step, inst.params, lower, spacing,
                  n, periodic, strides, np.zeros((0, 1)), np.array([-1.8]), np.array([1.8]), 3, 42,
                  iteration, 0, 0.95, 0.0, 1, target_mask(grid, problem.cost), 0.05, 1, 4)
    np.testing.assert_allclose(new, expected, rtol=2e-5, atol=2e-5)
    picked = candidates[np.arange(grid.size), choice, 0]
    np.testing.assert_allclose(policy[:, 0], picked, atol=1e-5)


def test_random_draws_are_uniform_and_depend_on_every_argument():
    draws = np.array([kernels.uniform(1, 2, s, 0) for s in range(20000)])
    assert 0 <= draws.min() and draws.max() < 1
    assert abs(draws.mean() - 0.5) < 0.01 and abs(draws.std() - np.sqrt(1 / 12)) < 0.01
    base = kernels.uniform(1, 2, 3, 4)
    assert len({base, kernels.uniform(9, 2, 3, 4), kernels.uniform(1, 9, 3, 4),
                kernels.uniform(1, 2, 9, 4), kernels.uniform(1, 2, 3, 9)}) == 5
