"""Value iteration against problems with known answers, and the solver's controls."""

import numba
import numpy as np
import pytest

from core.dp.problem import (ActionSet, DiscountedCost, DPProblem, MinTimeCost, SolveCancelled,
                             SolveDiverged)
from core.dp.solver import solve, table_bytes, uses_cache
from core.grid import Grid
from core.models import get_model


def _double_integrator(n=81, dt=0.05, **kw):
    grid = Grid.create([-2, -2], [2, 2], [n, n])
    return DPProblem(get_model("linear").resolve({}), grid, ActionSet((-1.0,), (1.0,), (3,)),
                     MinTimeCost((-0.1, -0.1), (0.1, 0.1)), dt=dt, tolerance=1e-6,
                     max_iterations=20000, **kw)


def _bang_bang_time(x, v):
    """Minimum time to the origin of ẍ = u, |u| ≤ 1."""
    above = x + v * np.abs(v) / 2 > 0
    return np.where(above, v + 2 * np.sqrt(np.maximum(0.5 * v * v + x, 0)),
                    -v + 2 * np.sqrt(np.maximum(0.5 * v * v - x, 0)))


def _two_point_time(x1, v1, x2, v2):
    """Minimum time of ẍ = u, |u| ≤ 1 from (x1, v1) to (x2, v2): u = +1 then −1, or −1 then
    +1, switching where the two parabolas through the states meet."""
    best = np.inf
    for sign in (1.0, -1.0):
        meet = sign * ((x2 + sign * v2 ** 2 / 2) - (x1 - sign * v1 ** 2 / 2))
        vs = sign * np.sqrt(np.maximum(meet, 0.0))
        ok = (meet >= 0) & (sign * (vs - v1) >= -1e-12) & (sign * (vs - v2) >= -1e-12)
        best = np.where(ok, np.minimum(best, sign * (2 * vs - v1 - v2)), best)
    return best


def _box_time(x, v, half, n=201):
    """Minimum time to the box |x|, |v| ≤ half: to the nearest of n points per edge."""
    s = np.linspace(-half, half, n)
    edge = np.concatenate([np.stack([s, np.full(n, c)], 1) for c in (half, -half)]
                          + [np.stack([np.full(n, c), s], 1) for c in (half, -half)])
    t = _two_point_time(x[:, None], v[:, None], edge[None, :, 0], edge[None, :, 1]).min(axis=1)
    return np.where((np.abs(x) <= half) & (np.abs(v) <= half), 0.0, t)


def test_min_time_double_integrator_matches_bang_bang_solution():
    pts = np.random.default_rng(0).uniform(-2, 2, (50, 2))
    np.testing.assert_allclose(_two_point_time(pts[:, 0], pts[:, 1], 0.0, 0.0),
                               _bang_bang_time(pts[:, 0], pts[:, 1]), atol=1e-12)
    errors = []
    for n in (81, 161):       # the scheme's error (thesis eq. 3.9) falls with the grid step
        problem = _double_integrator(n=n)
        result = solve(problem)
        assert result.converged and result.residual < 1e-6
        pts = problem.grid.points()
        exact = _box_time(pts[:, 0], pts[:, 1], 0.1).reshape(problem.grid.shape)
        region = (exact < 2.5) & (np.abs(pts[:, 0]).reshape(problem.grid.shape) < 1.5)
        errors.append(np.abs(result.time - exact)[region])
    assert np.median(errors[1]) < 0.1 and errors[1].mean() < 0.15
    assert np.median(errors[1]) < 0.75 * np.median(errors[0])
    problem = _double_integrator()
    result = solve(problem)
    # Kruzkov transform and basin are consistent
    finite = np.isfinite(result.time)
    np.testing.assert_allclose(result.time[finite], -np.log1p(-result.value[finite].astype(float)), rtol=1e-5)
    assert np.array_equal(result.basin == 1, result.value < 1 - problem.basin_epsilon)
    # far from the target, states that leave the box have v = 1 and no finite time
    assert result.value[0, 0] == pytest.approx(1.0, abs=1e-3) and result.basin[0, 0] == 0
    # the policy pushes towards the origin: u = −1 above the switching curve
    i, j = problem.grid.nearest_index(0, 1.0), problem.grid.nearest_index(1, 0.5)
    assert result.policy[i, j, 0] == -1.0


def test_a_target_edge_on_a_grid_point_holds_that_point():
    """Found by probing (2026-12-25): on a 0.05 grid from −2 the point meant to be 0.05 is
    0.05000000000000027, and a ±0.05 box held 4 points instead of 9 (lopsided, and the times
    near it 6 % long)."""
    from core.dp.solver import target_mask
    from core.dp.numpy_reference import target_states
    grid = Grid.create([-2, -2], [2, 2], [81, 81])
    box = MinTimeCost((-0.05, -0.05), (0.05, 0.05))
    mask = target_mask(grid, box).reshape(grid.shape)
    assert mask.sum() == 9 and mask[39:42, 39:42].all()
    problem = DPProblem(get_model("linear").resolve({}), grid, ActionSet((-1.0,), (1.0,), (3,)),
                        box, dt=0.05)
    np.testing.assert_array_equal(target_states(problem), mask.ravel())
    # a box between two points holds none: an edge a rounding away from a point holds it only
    assert not grid.has_point_in(0, 0.051, 0.099) and grid.has_point_in(0, 0.05 + 1e-14, 0.06)
    assert target_mask(grid, MinTimeCost((0.0, 0.0), (0.05 - 1e-6, 0.0))).sum() == 1


def test_a_target_on_a_periodic_axis_wraps_across_the_seam():
    """Found by probing (2026-12-25): the pendulum's upright box [−π − 0.5, −π + 0.5] held the
    points from −π up but not those below π, the same angles, so the value was lopsided
    (|V(θ, ω) − V(−θ, −ω)| up to 0.2) in a job that reported success."""
    from core.dp.numpy_reference import target_states
    from core.dp.solver import target_mask
    grid = Grid.create([-np.pi, -6], [np.pi, 6], [40, 41], [True, False])
    theta = grid.axis(0)
    for lo, hi in ((-np.pi - 0.5, -np.pi + 0.5), (np.pi - 0.5, np.pi + 0.5),
                   (9 * np.pi - 0.5, 9 * np.pi + 0.5)):
        held = target_mask(grid, MinTimeCost((lo, -0.5), (hi, 0.5))).reshape(grid.shape)
        angles = np.sort(theta[held.any(axis=1)])
        expected = np.sort(theta[np.abs(np.abs(theta) - np.pi) <= 0.5])
        np.testing.assert_array_equal(angles, expected)
        assert len(expected) == 7      # −π and three on each side of the seam
        problem = DPProblem(get_model("pendulum").resolve({}), grid,
                            ActionSet((-1.0,), (1.0,), (3,)), MinTimeCost((lo, -0.5), (hi, 0.5)),
                            dt=0.05)
        np.testing.assert_array_equal(target_states(problem), held.ravel())
    small = Grid.create([-np.pi], [np.pi], [20], [True])
    assert small.has_point_in(0, 3.0, 3.5)       # −π is π
    assert not small.has_point_in(0, 0.05, 0.1)


def test_discounted_linear_quadratic_matches_riccati():
    a, rho = 0.5, 0.5
    inst = get_model("linear").resolve({"A": [[a]], "B": [[1.0]]})
    errors = []
    for n, dt in [(81, 0.05), (161, 0.025)]:
        grid = Grid.create([-2], [2], [n])
        problem = DPProblem(inst, grid, ActionSet((-4.0,), (4.0,), (161,)),
                            DiscountedCost(float(np.exp(-rho * dt))), dt=dt, tolerance=1e-6,
                            max_iterations=50000)
        result = solve(problem)
        p = ((2 * a - rho) + np.sqrt((2 * a - rho) ** 2 + 4)) / 2  # 2aP − ρP + 1 − P² = 0
        x = grid.axis(0)
        inner = np.abs(x) <= 1.0
        errors.append(np.max(np.abs(result.value[inner] - p * x[inner] ** 2)))
        np.testing.assert_allclose(result.policy[inner, 0], -p * x[inner], atol=0.06)
    assert errors[1] < errors[0] < 0.1  # and it converges as the grid is refined


def test_random_sampling_is_reproducible_and_independent_of_threads():
    def run(seed, threads):
        numba.set_num_threads(threads)
        try:
            problem = DPProblem(get_model("pendulum").resolve({}),
                                Grid.create([-np.pi, -8], [np.pi, 8], [31, 31], [True, False]),
                                ActionSet((-1.8,), (1.8,), samples=2, seed=seed),
                                DiscountedCost(0.95), dt=0.05, max_iterations=30)
            return solve(problem)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)

    a, b, c = run(1, numba.config.NUMBA_NUM_THREADS), run(1, 1), run(2, 1)
    assert np.array_equal(a.value, b.value) and np.array_equal(a.policy, b.policy)
    assert not np.array_equal(a.policy, c.policy)
    assert a.backups == 30 * 31 * 31 * 3  # two draws plus the held action


def test_sampling_approaches_the_exhaustive_solution():
    base = _double_integrator(n=41, dt=0.1)
    exhaustive = solve(base)
    sampled = solve(DPProblem(base.model, base.grid, ActionSet((-1.0,), (1.0,), samples=4, seed=3),
                              base.cost, dt=0.1, tolerance=1e-6, max_iterations=20000))
    both = (exhaustive.basin == 1) & (sampled.basin == 1)
    assert both.sum() > 0.9 * exhaustive.basin.sum()
    assert np.median(np.abs(sampled.time[both] - exhaustive.time[both])) < 0.1


def test_progress_is_reported_every_sweep_and_cancel_stops_the_solve():
    seen = []
    problem = _double_integrator(n=41, dt=0.1)
    result = solve(problem, progress=seen.append)
    assert [p.iteration for p in seen] == list(range(1, result.iterations + 1))
    assert seen[-1].residual == result.residual
    assert all(b.elapsed_s >= a.elapsed_s for a, b in zip(seen, seen[1:]))
    assert any(p.eta_s is not None for p in seen)

    calls = []
    with pytest.raises(SolveCancelled):
        solve(problem, should_stop=lambda: calls.append(1) or len(calls) > 5)
    assert len(calls) == 6


def test_resuming_from_a_checkpoint_gives_the_uninterrupted_result():
    problem = _double_integrator(n=41, dt=0.1)
    full = solve(problem)
    snapshot = {}

    def keep(p):
        if p.iteration == 10:
            snapshot.update(value=p.value.copy(), policy=p.policy.copy())

    solve(problem, progress=keep)
    resumed = solve(problem, initial=(snapshot["value"], snapshot["policy"]), start_iteration=10)
    assert resumed.iterations == full.iterations
    np.testing.assert_array_equal(resumed.value, full.value)


def test_cache_choice_and_memory_estimate():
    problem = _double_integrator(n=41)
    assert uses_cache(problem)
    no_cache = DPProblem(problem.model, problem.grid, problem.actions, problem.cost, dt=0.05,
                         cache_transitions=False)
    per_state = 4 * 2 + 4 + 1 + 1 + 1 + 2 * 8   # tables, policy, target; basin masks, float64 times
    assert table_bytes(no_cache) == 41 * 41 * per_state
    assert table_bytes(problem) == 41 * 41 * (per_state + 3 * 3 * 4)
    a, b = solve(problem), solve(no_cache)
    assert a.cached_transitions and not b.cached_transitions
    np.testing.assert_allclose(a.value, b.value, atol=1e-4)


def test_cancel_is_noticed_while_transitions_are_cached():
    problem = _double_integrator(n=201)
    calls = []
    with pytest.raises(SolveCancelled, match="caching"):
        solve(problem, should_stop=lambda: calls.append(1) or len(calls) > 3)
    assert len(calls) == 4


def test_caching_blocks_keep_their_model_steps_below_the_bound(monkeypatch):
    """With room for 300 model steps between two checks, 3 candidates × 1 substep each, the
    caching pass checks every 100 states: 17 blocks of 1681 states, then the one sweep."""
    from core.dp import solver
    problem = DPProblem(get_model("linear").resolve({}), Grid.create([-2, -2], [2, 2], [41, 41]),
                        ActionSet((-1.0,), (1.0,), (3,)), MinTimeCost((-0.1, -0.1), (0.1, 0.1)),
                        dt=0.05, max_iterations=1)
    monkeypatch.setattr(solver, "MAX_SWEEP_STEPS", 300)
    calls = []
    fresh = solve(problem, should_stop=lambda: calls.append(1))   # None: never stop
    assert fresh.cached_transitions and len(calls) == 17 + 1
    monkeypatch.undo()
    np.testing.assert_array_equal(fresh.value, solve(problem).value)   # the blocks change nothing


def test_a_diverging_solve_raises_instead_of_succeeding():
    inst = get_model("linear").resolve({"A": [[1e9]], "B": [[1.0]]})  # stiff and unstable
    problem = DPProblem(inst, Grid.create([-1], [1], [11]), ActionSet((-1.0,), (1.0,), (3,)),
                        DiscountedCost(0.9), dt=0.1, substeps=2)
    with pytest.raises(SolveDiverged, match="infinite or NaN"):
        solve(problem)


def test_cached_arrivals_on_a_periodic_axis_stay_below_its_last_point_plus_one():
    """Cached positions are float32: a pendulum at dt 1e-6 arrives just below θ's point 31,
    which float32 rounds to 31 itself; stored as 31 the sweep read past the value table."""
    from core.dp import solver
    grid = Grid.create([-np.pi, -8], [np.pi, 8], [31, 31], [True, False])
    problem = DPProblem(get_model("pendulum").resolve({}), grid,
                        ActionSet((-1.8,), (1.8,), (5,)), DiscountedCost(0.95), dt=1e-6)
    positions, _ = solver._cached_transitions(problem, problem.actions.table(),
                                              problem.backup_constants()[3], 4, None)
    theta = positions[..., 0]
    assert np.all(theta[np.isfinite(theta)] < 31) and np.any(theta == 0)
    assert solve(problem).iterations == solve(problem).iterations == 88



def test_a_solve_whose_values_outgrow_the_tolerance_settles_at_the_tables_precision():
    """Found by probing (2026-12-25): with values about 148 the float32 table cannot change
    by less than about 1e-5, so a tolerance of 1e-6 was never met: the residual stayed at
    6.7e-6 from sweep 1000 to 3000 and the solve reported no convergence at its limit."""
    from core.dp.spec import problem_from_spec
    spec = {"model": {"name": "pendulum", "params": {"alpha": 100.0}},
            "grid": {"lower": [-np.pi, -8], "upper": [np.pi, 8], "divisions": [40, 41]},
            "actions": {"lower": [-1.8], "upper": [1.8], "divisions": [9]},
            "cost": {"type": "discounted", "gamma": 0.98}, "dt": 0.02, "tolerance": 1e-6,
            "max_iterations": 3000}
    r = solve(problem_from_spec(spec))
    assert r.converged and r.iterations < 3000
    assert 1e-6 <= r.residual <= r.residual_floor
    assert r.residual_floor == pytest.approx(np.finfo(np.float32).eps * np.abs(r.value).max())
    more = solve(problem_from_spec(dict(spec, max_iterations=r.iterations + 200)),
                 initial=(r.value, r.policy), start_iteration=r.iterations)
    # settled again at once, having moved by rounding only
    assert more.converged and more.iterations - r.iterations <= 60
    assert np.abs(more.value - r.value).max() <= r.residual_floor
