"""Value iteration: repeat sweeps until the max-norm change falls below the tolerance."""

from __future__ import annotations

import math
import time
from typing import Callable

import numba
import numpy as np

from core.dp import kernels
from core.dp.problem import (ActionSet, DPProblem, DPResult, MinTimeCost, SolveCancelled,
                             SolveDiverged, SweepProgress)
from core.grid import Grid
from core.models.base import counted

CACHE_LIMIT_BYTES = 1 << 30
CACHE_BLOCK_STATES = 4096


def _cache_bytes(problem: DPProblem) -> int:
    pairs = problem.grid.size * (0 if problem.actions.samples else problem.actions.candidates_per_state)
    return pairs * (problem.grid.ndim + 1) * 4


def uses_cache(problem: DPProblem) -> bool:
    """Whether the solve caches f̂ (exhaustive actions only; by default when ≤ 1 GiB)."""
    if problem.actions.samples:
        return False
    if problem.cache_transitions is None:
        return _cache_bytes(problem) <= CACHE_LIMIT_BYTES
    return problem.cache_transitions


VALUE_TABLE_BYTES = 4 * 2   # per state: the two float32 value tables every solve holds
# Model steps between two looks at should_stop: a cancel waits for them. At the 5.3–17.7 M
# on-the-fly backups/s measured on this machine's two cores (docs/benchmarks.md), 2e9 of
# them take 2–6 minutes.
MAX_SWEEP_STEPS = 2_000_000_000


# per state, what ``_result`` builds beside the tables a solve holds to its end: a
# discounted solve's |V| (float32) for the residual floor; a min-time solve's basin mask, its
# uint8 copy and two float64 tables at once (-log1p(-V) and np.where's time; the float32
# time comes once one of them is gone). Uncounted, a min-time solve peaked at 1.7 times the
# estimate (31 bytes a state against 18, linear model, uncached).
RESULT_BYTES = {False: 4, True: 1 + 1 + 2 * 8}


def table_bytes(problem: DPProblem) -> int:
    """Bytes of the arrays a solve holds at its peak: two value tables, policy, target and
    the cached transitions, with what ``_result`` builds beside them (``RESULT_BYTES``)."""
    s = problem.grid.size
    per_state = VALUE_TABLE_BYTES + 4 * problem.model.action_dim + 1
    per_state += RESULT_BYTES[bool(problem.min_time)]
    return s * per_state + (_cache_bytes(problem) if uses_cache(problem) else 0)


def steps_between_checks(problem: DPProblem) -> int:
    """Model steps simulated between two looks at ``should_stop``: an uncached sweep
    simulates every candidate of every state; the caching pass works in blocks of states
    that keep below MAX_SWEEP_STEPS, one state at least (its cached sweeps only interpolate)."""
    return _steps_per_state(problem) * (1 if uses_cache(problem) else problem.grid.size)


def require_bounded_sweeps(problem: DPProblem) -> None:
    """Raise ValueError if more than MAX_SWEEP_STEPS model steps would run between two checks
    for a cancel (the bound every DP solve a job runs is held to)."""
    steps = steps_between_checks(problem)
    if steps > MAX_SWEEP_STEPS:
        raise ValueError(f"{steps:,} model steps would run between two checks for a cancel "
                         "(an uncached sweep simulates states × candidate actions × substeps, "
                         "the caching pass at least one state's candidates × substeps); at most "
                         f"{MAX_SWEEP_STEPS:,}: use fewer states, actions or substeps, or cached "
                         "transitions (exhaustive actions)")


def _steps_per_state(problem: DPProblem) -> int:
    return problem.actions.candidates_per_state * problem.substeps


def target_mask(grid: Grid, cost) -> np.ndarray:
    """(size,) uint8, 1 on grid points inside the min-time target box."""
    if not isinstance(cost, MinTimeCost):
        return np.zeros(grid.size, dtype=np.uint8)
    mask = np.ones(grid.shape, dtype=bool)
    for i in range(grid.ndim):
        inside = grid.within(i, cost.target_lower[i], cost.target_upper[i])
        shape = [1] * grid.ndim
        shape[i] = -1
        mask &= inside.reshape(shape)
    return mask.ravel().astype(np.uint8)


def _chunks(size: int) -> int:
    return max(1, min(size, numba.get_num_threads() * kernels.CHUNKS_PER_THREAD))


class _Eta:
    """Estimates sweeps left from the recent geometric decay of the residual."""

    def __init__(self, tolerance: float, window: int = 20):
        self.tolerance, self.window, self.history = tolerance, window, []

    def update(self, residual: float, sweep_s: float) -> float | None:
        self.history.append(residual)
        if len(self.history) <= self.window:
            return None
        old = self.history[-1 - self.window]
        if residual <= self.tolerance:
            return 0.0
        if not (0 < residual < old):
            return None
        rate = (residual / old) ** (1.0 / self.window)
        return math.log(self.tolerance / residual) / math.log(rate) * sweep_s


def solve(problem: DPProblem, progress: Callable[[SweepProgress], None] | None = None,
          should_stop: Callable[[], bool] | None = None,
          initial: tuple[np.ndarray, np.ndarray] | None = None,
          start_iteration: int = 0) -> DPResult:
    """Run value iteration on ``problem``.

    ``progress`` is called after every sweep; when ``should_stop()`` returns
    True the solve raises ``SolveCancelled``. ``initial`` = (value, policy)
    resumes from a checkpoint taken after ``start_iteration`` sweeps.
    """
    started = time.perf_counter()
    grid, model, actions = problem.grid, problem.model, problem.actions
    lower, spacing, n, periodic, strides = grid.kernel_arrays()
    target = target_mask(grid, problem.cost)
    table = actions.table()
    value, policy = _initial_tables(problem, target, initial)
    value_new = value.copy()
    min_time, gamma, outside, clamp = problem.backup_constants()
    chunks = _chunks(grid.size)
    cached = uses_cache(problem)
    if cached:
        positions, costs = _cached_transitions(problem, table, clamp, chunks, should_stop)
    a_lo = np.asarray(actions.lower, dtype=np.float64)
    a_hi = np.asarray(actions.upper, dtype=np.float64)

    eta = _Eta(problem.tolerance)
    iteration, residual = start_iteration, math.inf
    settling = _Settling(problem.tolerance)
    while iteration < problem.max_iterations and not settling.done:
        _check_stop(should_stop, f"cancelled after {counted(iteration, 'sweep')}")
        sweep_started = time.perf_counter()
        if cached:
            residual = kernels.sweep_cached(value, value_new, policy, positions, costs, table, n,
                                            periodic, strides, min_time, gamma,
                                            outside, target, problem.dt, chunks)
        else:
            residual = kernels.sweep(value, value_new, policy, model.step, model.params, lower,
                                     spacing, n, periodic, strides, table, a_lo, a_hi, actions.samples, actions.seed, iteration,
                                     min_time, gamma, outside, clamp, target,
                                     problem.dt, problem.substeps, chunks)
        value, value_new = value_new, value
        iteration += 1
        settling.update(residual, value)
        if not math.isfinite(residual):
            raise SolveDiverged(f"the value table became infinite or NaN in sweep {iteration}: "
                                "the dynamics or the cost overflow on this grid (try a smaller dt, "
                                "tighter bounds or an outside_value)")
        if progress is not None:
            now = time.perf_counter()
            progress(SweepProgress(iteration, float(residual), now - started,
                                   eta.update(residual, now - sweep_started), value, policy))

    wall = time.perf_counter() - started
    return _result(problem, value, policy, iteration, float(residual), settling.done, wall,
                   (iteration - start_iteration) * grid.size * actions.candidates_per_state, cached)


def _check_stop(should_stop, message: str) -> None:
    if should_stop is not None and should_stop():
        raise SolveCancelled(message)


def _cached_transitions(problem: DPProblem, table: np.ndarray, clamp: int, chunks: int,
                        should_stop) -> tuple[np.ndarray, np.ndarray]:
    """Arrival positions and step costs of every (state, candidate), filled in blocks so
    that a cancel is noticed while caching."""
    grid, model = problem.grid, problem.model
    lower, spacing, n, periodic, _ = grid.kernel_arrays()
    positions = np.empty((grid.size, table.shape[0], grid.ndim), dtype=np.float32)
    costs = np.empty((grid.size, table.shape[0]), dtype=np.float32)
    block = max(1, min(max(CACHE_BLOCK_STATES, grid.size // 64),
                       MAX_SWEEP_STEPS // _steps_per_state(problem)))
    for first in range(0, grid.size, block):
        _check_stop(should_stop, "cancelled while caching transitions")
        last = min(grid.size, first + block)
        kernels.fill_transitions(model.step, model.params, lower, spacing, n, periodic, table,
                                 problem.dt, problem.substeps, clamp, positions, costs, first,
                                 last, min(chunks, last - first))
    return positions, costs


def _initial_tables(problem: DPProblem, target: np.ndarray, initial):
    size, m = problem.grid.size, problem.model.action_dim
    if initial is not None:
        value = np.ascontiguousarray(initial[0], dtype=np.float32).reshape(size).copy()
        policy = np.ascontiguousarray(initial[1], dtype=np.float32).reshape(size, m).copy()
        return value, policy
    start = 1.0 if problem.min_time else 0.0
    value = np.full(size, start, dtype=np.float32)
    value[target == 1] = 0.0
    mid = (np.asarray(problem.actions.lower) + np.asarray(problem.actions.upper)) / 2
    policy = np.tile(mid.astype(np.float32), (size, 1))
    return value, policy


def residual_floor(value: np.ndarray) -> float:
    """One unit in the last place of the table's largest |value| (about): float32 cannot
    store a smaller change there, so sweeps settle near this residual whatever the tolerance
    (a value of 148 stayed at 6.7e-6 for 2000 sweeps against a tolerance of 1e-6)."""
    return float(np.finfo(np.float32).eps) * float(np.max(np.abs(value)))


class _Settling:
    """Whether sweeps are done: the residual is below the tolerance, or it has reached the
    table's rounding (at most ``residual_floor``) and made no new low for ``STALL_SWEEPS``."""

    STALL_SWEEPS = 50

    def __init__(self, tolerance: float):
        self.tolerance, self.lowest, self.since, self.done = tolerance, math.inf, 0, False

    def update(self, residual: float, value: np.ndarray) -> None:
        if residual < self.lowest:
            self.lowest, self.since = residual, 0
        else:
            self.since += 1
        stalled = self.since >= self.STALL_SWEEPS     # the floor is read only then
        self.done = residual < self.tolerance or (stalled and residual <= residual_floor(value))


def _result(problem, value, policy, iterations, residual, converged, wall, backups,
            cached) -> DPResult:
    shape = problem.grid.shape
    v = value.reshape(shape)
    basin = time_to_target = None
    if problem.min_time:
        inside = v < 1.0 - problem.basin_epsilon
        basin = inside.astype(np.uint8)
        with np.errstate(divide="ignore"):
            time_to_target = np.where(inside, -np.log1p(-v.astype(np.float64)), np.inf)
        time_to_target = time_to_target.astype(np.float32)
    return DPResult(value=v, policy=policy.reshape(shape + (problem.model.action_dim,)),
                    basin=basin, time=time_to_target, iterations=iterations, residual=residual,
                    residual_floor=residual_floor(value),
                    converged=converged, wall_s=wall, backups=backups,
                    cached_transitions=cached)


def warm_up() -> None:
    """Compile (or load from the on-disk cache) every kernel on a tiny problem per model."""
    from core.dp.problem import DiscountedCost
    from core.models import MODELS

    for model in MODELS.values():
        inst = model.resolve({})
        d = inst.state_dim
        grid = Grid.create([-1.0] * d, [1.0] * d, [3] * d)
        for samples in (0, 2):
            acts = ActionSet(tuple([-1.0] * inst.action_dim), tuple([1.0] * inst.action_dim),
                             tuple([2] * inst.action_dim), samples=samples)
            for cost in (DiscountedCost(0.9), MinTimeCost((-0.5,) * d, (0.5,) * d)):
                solve(DPProblem(inst, grid, acts, cost, dt=0.01, max_iterations=2))
