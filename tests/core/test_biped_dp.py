"""The continuous-time biped DP: problem checks, the sweep against its NumPy reference,
and small solves whose policies reach their targets."""

import numpy as np
import pytest

from core.biped import RUNNING, WALKING, BipedProblem, Target, solve, table_3_1_grids
from core.biped import kernels
from core.biped.numpy_reference import Reference
from core.biped.rollout import PolicyTables, rollout
from core.biped.solver import initial_tables
from core.models import smm

P = smm.params()
# coarse grids whose nodes still hold both targets' speeds (ẋ step 0.2 m/s, ż step 0.2 m/s)
SMALL = dict(flight_z=(0.6, 1.2, 7), alpha_deg=(40.0, 140.0, 11), leg=(0.8, 1.0, 5),
             step=(0.25, 1.30, 8), x_dot=(0.0, 4.0, 21), z_dot=(-2.0, 2.0, 21))


def small_problem(target=RUNNING, **kw):
    return BipedProblem(P, table_3_1_grids(**SMALL), target, **kw)


@pytest.mark.parametrize("grid, message", [
    (dict(step=(0.15, 1.30, 8)), "triangle inequality"),
    (dict(step=(0.25, 1.70, 8)), "triangle inequality"),
    (dict(leg=(0.8, 1.05, 5)), "rest length"),
    (dict(alpha_deg=(0.0, 140.0, 11)), "strictly between"),
    (dict(flight_z=(0.0, 1.2, 7)), "above the ground"),
])
def test_bad_grids_are_refused_with_the_reason(grid, message):
    with pytest.raises(ValueError, match=message):
        BipedProblem(P, table_3_1_grids(**{**SMALL, **grid}), RUNNING)


@pytest.mark.parametrize("target, message", [
    (Target(0.95, 5.0, -1.0), "x_dot"), (Target(0.95, 3.0, -3.0), "z_dot"),
    (Target(1.5, 3.0, -1.0), "heights"), (Target(0.95, 3.05, -1.0, 0.0, 0.0, 0.0), "no grid node"),
])
def test_targets_outside_the_grid_are_refused(target, message):
    with pytest.raises(ValueError, match=message):
        small_problem(target)


def test_table_3_1_has_the_thesis_state_count_and_every_double_support_node_is_feasible():
    problem = BipedProblem(P, table_3_1_grids(), RUNNING)
    flight, single, double = problem.sizes
    assert (single, double) == (51 * 21 * 26 * 21, 21 * 21 * 36 * 26 * 21)
    assert 9e6 < problem.size < 1.1e7  # "approximately 10 million" (Sec. 3.5.1)
    assert problem.table_bytes() < 1 << 30


def test_the_improvement_sweep_matches_the_numpy_reference_on_random_nodes():
    problem = small_problem(samples=2)
    rng = np.random.default_rng(3)
    target = problem.target_mask()
    value = rng.uniform(0.2, 1.0, problem.size).astype(np.float32)
    value[target == 1] = 0.0
    policy = rng.uniform(10, 90, (problem.size, 2)).astype(np.float32)
    ref = Reference(problem, value, policy.copy())
    new = value.copy()
    arrivals = _arrival_arrays(problem.size, filled=True)
    lowers, spacings, ns, strides = problem.kernel_arrays()
    kernels.improve(value, new, policy, *arrivals, P, problem.cost, lowers, spacings, ns,
                    strides, problem.offsets, target, 10.0, 90.0, problem.stiffness_scale(), 2,
                    0, 7, False, 0.0, 4, 0, problem.size, problem.dt, problem.substeps)
    nodes = rng.choice(problem.size, 150, replace=False)
    expected = np.array([ref.improve(int(g), 7) for g in nodes])
    assert np.abs(new[nodes] - expected).max() < 2e-5
    assert (new[nodes] < value[nodes]).sum() > 30  # the sweep did improve many of them


def _arrival_arrays(size, filled):
    phase = np.full(size, 0 if filled else kernels.NO_ARRIVAL, dtype=np.int8)
    return (phase, np.zeros((size, 5), np.float32), np.zeros(size, np.float32),
            np.zeros(size, np.float32))


@pytest.fixture(scope="module")
def running_solution():
    problem = small_problem(RUNNING, max_rounds=60, tolerance=1e-4)
    return problem, solve(problem)


def test_a_small_solve_has_a_basin_in_every_phase_and_values_in_the_kruzkov_range(running_solution):
    problem, result = running_solution
    sizes = result.basin_sizes()
    assert all(n > 0 for n in sizes.values()), sizes
    assert sum(sizes.values()) > 0.5 * problem.size
    for v, t in zip(result.value, result.time):
        assert v.min() >= 0 and v.max() <= 1
        finite = np.isfinite(t)
        assert np.allclose(t[finite], -np.log1p(-v[finite].astype(np.float64)), rtol=1e-4)
    target = problem.target_mask()
    flat = np.concatenate([v.ravel() for v in result.value])
    assert (flat[target == 1] == 0).all() and (flat[target == 0] > 0).all()


def test_a_solve_stopped_while_its_basin_grows_is_not_converged():
    """Found by probing (2026-12-25): ``converged`` read only the mean change, so a solve cut
    off by ``max_rounds`` while its basin still grew said it had converged."""
    cut = solve(small_problem(RUNNING, max_rounds=1, tolerance=1e9))
    assert cut.rounds == 1 and cut.mean_change < 1e9 and not cut.converged
    done = solve(small_problem(RUNNING, max_rounds=200, tolerance=1e9))
    assert done.converged and 1 < done.rounds < 200


def test_more_rounds_never_raise_a_value(running_solution):
    problem, result = running_solution
    shorter = solve(small_problem(RUNNING, max_rounds=20, tolerance=1e-9))
    for a, b in zip(shorter.value, result.value):
        assert (b <= a + 1e-6).all()


def test_resuming_from_a_checkpoint_continues_the_same_solve():
    problem = small_problem(RUNNING, max_rounds=12, tolerance=1e-9)
    whole = solve(problem)
    first = solve(small_problem(RUNNING, max_rounds=6, tolerance=1e-9))
    saved = (np.concatenate([v.ravel() for v in first.value]),
             np.concatenate([p.reshape(-1, 2) for p in first.policy]))
    resumed = solve(problem, initial=saved, start_round=6)
    assert resumed.rounds == 12
    # the arrival cache is rebuilt from the incumbent actions, not restored, so the two
    # solves agree in aggregate rather than node by node
    gaps = np.concatenate([np.abs(a - b).ravel() for a, b in zip(whole.value, resumed.value)])
    assert gaps.mean() < 0.01
    for phase, n in whole.basin_sizes().items():
        assert abs(resumed.basin_sizes()[phase] - n) <= 0.02 * n + 5
    restarted = solve(small_problem(RUNNING, max_rounds=6, tolerance=1e-9))
    assert sum(resumed.basin_sizes().values()) > sum(restarted.basin_sizes().values())


def test_a_stop_request_ends_a_round_between_two_blocks_of_nodes(monkeypatch):
    # a round of Table 3.1's grids takes 20-40 s on two cores; a cancel waited for it to end
    import core.biped.solver as biped_solver
    from core.dp.problem import SolveCancelled

    problem = small_problem(RUNNING, max_rounds=5)
    steps = biped_solver.samples_per_round(problem) * problem.substeps
    monkeypatch.setattr(biped_solver, "BLOCK_STEPS", steps // 16 + 1)    # 16 blocks a sweep

    asked = []

    def should_stop():
        asked.append(1)
        return len(asked) > 3        # the round's check, then two block boundaries

    with pytest.raises(SolveCancelled, match="in round 1"):
        solve(problem, should_stop=should_stop)
    assert len(asked) == 4


def test_the_blocks_of_a_round_give_the_solve_of_one_sweep(monkeypatch):
    import core.biped.solver as biped_solver

    whole = solve(small_problem(RUNNING, max_rounds=6, tolerance=1e-9))
    monkeypatch.setattr(biped_solver, "BLOCK_STEPS", 1000)              # hundreds of blocks
    blocked = solve(small_problem(RUNNING, max_rounds=6, tolerance=1e-9))
    for a, b, pa, pb in zip(blocked.value, whole.value, blocked.policy, whole.policy):
        assert np.array_equal(a, b) and np.array_equal(pa, pb)


def test_a_rollout_from_the_walking_target_reaches_the_running_target(running_solution):
    problem, result = running_solution
    start = np.array([np.pi / 2, WALKING.z, WALKING.x_dot, WALKING.z_dot])
    r = rollout(PolicyTables.from_result(problem, result), smm.SINGLE, start, duration=4.0)
    assert not r.fell
    assert np.isfinite(r.reached_at), r.summary()
    t = r.time.searchsorted(r.reached_at)
    z, xd, zd = r.state[t, 1:]
    assert abs(z - RUNNING.z) <= 0.03 and abs(xd - 3.0) <= 0.1 and abs(zd + 1.0) <= 0.1
    assert set(np.unique(r.phase)) >= {0, 1}  # it ran: flight phases appeared
    assert (r.events[:, 1] == 0).sum() >= 1
    # the whole duration, though every placement cuts its horizon short (found by probing,
    # 2026-12-25: each touchdown lost up to a dt, 2.9 of 3 s walked)
    assert r.time[-1] == pytest.approx(4.0, abs=1e-9) and r.summary()["duration_s"] == r.time[-1]
    assert np.all(np.diff(r.time) <= problem.dt + 1e-12)


def test_the_warm_up_compiles_every_kernel_a_biped_job_enters():
    # in a process of its own: this one may have compiled them in other tests
    import subprocess
    import sys
    script = ("from core.biped import kernels, rollout\n"
              "from core.biped.gait_events import kernels as events\n"
              "from core.biped.warm_up import warm_up\n"
              "warm_up()\n"
              "print([len(k.signatures) for k in (kernels.improve, kernels.evaluate, "
              "rollout.run, events.improve)])\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=600, check=True).stdout
    assert out.strip() == "[1, 1, 1, 1]"
