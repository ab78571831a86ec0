"""Rounds of one improvement sweep and ``evaluation_sweeps`` policy evaluations until the
mean absolute change of a round falls below the tolerance."""

from __future__ import annotations

import math
import resource
import time
from dataclasses import dataclass
from typing import Callable

import numba
import numpy as np

from core.biped import kernels
from core.biped.problem import PHASES, BipedProblem
from core.dp.problem import SolveCancelled, SolveDiverged, SweepProgress
from core.models.base import counted

CHUNKS_PER_THREAD = 64
# An improvement sweep runs in blocks of about BLOCK_STEPS RK4 steps, with a stop check
# between them: a round of Table 3.1's grids (2e7 steps) took 20-40 s on two cores, too long
# for a cancel to wait. Each block costs a parallel launch: 16 blocks made a sweep of the
# 1.16 M-state grid 10-20 % slower, so sweeps below BLOCK_STEPS stay one call.
BLOCK_STEPS = 10_000_000


@dataclass
class BipedResult:
    """Per-phase tables (shaped like each phase's grid) and the solve's figures.

    ``time`` is T = −ln(1 − v) for the minimum-time cost (inf outside the basin);
    ``policy`` holds the stance-leg stiffnesses in m g / l0 (trailing, leading in double
    support; slot 1 is unused in single support, both in flight).
    """

    value: tuple[np.ndarray, ...]
    policy: tuple[np.ndarray, ...]
    basin: tuple[np.ndarray, ...]
    time: tuple[np.ndarray, ...] | None
    rounds: int
    mean_change: float
    max_change: float
    converged: bool
    wall_s: float
    samples: int
    peak_rss_bytes: int

    @property
    def samples_per_s(self) -> float:
        return self.samples / self.wall_s if self.wall_s > 0 else math.inf

    names: tuple[str, ...] = PHASES  # of the tables: phases, or gait-event surfaces

    def basin_sizes(self) -> dict[str, int]:
        return {name: int(b.sum()) for name, b in zip(self.names, self.basin)}


def chunk_count(size: int) -> int:
    return max(1, min(size, numba.get_num_threads() * CHUNKS_PER_THREAD))


def blocks(size: int, steps: int) -> list[tuple[int, int]]:
    """The node ranges of one improvement sweep of ``steps`` RK4 steps, run one after
    another."""
    count = max(1, min(size, -(-steps // BLOCK_STEPS)))
    return [(b * size // count, (b + 1) * size // count) for b in range(count)]


def samples_per_round(problem: BipedProblem) -> int:
    """Simulations of one improvement sweep: flight nodes one step and one placement, single
    support ``samples`` steps and one placement, double support ``samples`` steps."""
    flight, single, double = problem.sizes
    return 2 * flight + single + (single + double) * problem.samples


def initial_tables(problem: BipedProblem, target: np.ndarray):
    value = np.full(problem.size, problem.fail_value, dtype=np.float32)
    value[target == 1] = 0.0
    mid = 0.5 * (problem.stiffness[0] + problem.stiffness[1])
    policy = np.full((problem.size, 2), mid, dtype=np.float32)
    return value, policy


def solve(problem: BipedProblem, progress: Callable[[SweepProgress], None] | None = None,
          should_stop: Callable[[], bool] | None = None,
          initial: tuple[np.ndarray, np.ndarray] | None = None,
          start_round: int = 0) -> BipedResult:
    """Solve ``problem``; ``initial`` = (value, policy) resumes after ``start_round`` rounds."""
    started = time.perf_counter()
    target = problem.target_mask()
    if initial is None:
        value, policy = initial_tables(problem, target)
    else:
        value = np.ascontiguousarray(initial[0], dtype=np.float32).reshape(problem.size).copy()
        policy = np.ascontiguousarray(initial[1], dtype=np.float32).reshape(problem.size, 2).copy()
    arr_phase = np.full(problem.size, kernels.NO_ARRIVAL, dtype=np.int8)
    arr_pos = np.zeros((problem.size, 5), dtype=np.float32)
    arr_cost = np.zeros(problem.size, dtype=np.float32)
    arr_decay = np.zeros(problem.size, dtype=np.float32)
    lowers, spacings, ns, strides = problem.kernel_arrays()
    offsets = problem.offsets
    chunks = chunk_count(problem.size)
    per_round = samples_per_round(problem)
    steps_per_round = per_round * problem.substeps
    k_lo, k_hi = problem.stiffness

    def improve(value, value_new, rounds):
        for block, (first, last) in enumerate(blocks(problem.size, steps_per_round)):
            if block and should_stop is not None and should_stop():
                raise SolveCancelled(f"cancelled in round {rounds + 1}, after {rounds} rounds")
            kernels.improve(value, value_new, policy, arr_phase, arr_pos, arr_cost, arr_decay,
                            problem.params, problem.cost, lowers, spacings, ns, strides,
                            offsets, target, k_lo, k_hi, problem.stiffness_scale(),
                            problem.samples, problem.seed, rounds,
                            rounds == start_round and initial is not None,
                            problem.switch_threshold, chunk_count(last - first), first, last,
                            problem.dt, problem.substeps)

    def evaluate(value, value_new):
        kernels.evaluate(value, value_new, arr_phase, arr_pos, arr_cost, arr_decay, ns,
                         strides, offsets, kernels.PHASE_DIMS, target, chunks)

    run = iterate(problem, value, policy, improve, evaluate, per_round, start_round, progress,
                  should_stop, started)
    return result(problem, run, policy, time.perf_counter() - started)


@dataclass(frozen=True)
class Rounds:
    """Where ``iterate`` stopped: the value table, the rounds done, the last round's mean and
    largest change, samples drawn, and whether it stopped by the convergence rule (not by
    ``max_rounds``)."""

    value: np.ndarray
    rounds: int
    mean_change: float
    max_change: float
    samples: int
    converged: bool


def iterate(problem, value, policy, improve, evaluate, per_round, start_round, progress,
            should_stop, started) -> Rounds:
    """Rounds of ``improve(value, value_new, round)`` then ``problem.evaluation_sweeps`` of
    ``evaluate(value, value_new)``, each writing ``value_new`` from ``value``, until the mean
    absolute change of a round is below ``problem.tolerance`` in a round that added no node to
    the basin (a round that only opens a few far states first is not convergence), or
    ``problem.max_rounds``."""
    value_new = value.copy()
    rounds, mean_change, max_change, samples = start_round, math.inf, math.inf, 0
    inside = problem.fail_value * (1 - problem.basin_epsilon)
    basin, grew = int((value < inside).sum()), True
    while rounds < problem.max_rounds and (mean_change >= problem.tolerance or grew):
        if should_stop is not None and should_stop():
            raise SolveCancelled(f"cancelled after {counted(rounds, 'round')}")
        before = value.copy()
        improve(value, value_new, rounds)
        value, value_new = value_new, value
        for _ in range(problem.evaluation_sweeps):
            if should_stop is not None and should_stop():
                raise SolveCancelled(f"cancelled in round {rounds + 1}, after {rounds} rounds")
            evaluate(value, value_new)
            value, value_new = value_new, value
        rounds += 1
        samples += per_round
        change = np.abs(value - before)
        mean_change, max_change = float(change.mean()), float(change.max())
        now = int((value < inside).sum())
        basin, grew = now, now != basin
        if not math.isfinite(mean_change):
            raise SolveDiverged(f"the value table became NaN in round {rounds}")
        if progress is not None:
            progress(SweepProgress(rounds, mean_change, time.perf_counter() - started, None,
                                   value, policy))
    return Rounds(value, rounds, mean_change, max_change, samples,
                  mean_change < problem.tolerance and not grew)


def split(problem: BipedProblem, flat: np.ndarray) -> tuple[np.ndarray, ...]:
    """The per-phase views of a flat (size, ...) table, shaped like each phase's grid."""
    o = problem.offsets
    return tuple(flat[o[q]:o[q + 1]].reshape(g.shape + flat.shape[1:])
                 for q, g in enumerate(problem.grids))


def result(problem, run: Rounds, policy, wall, names=PHASES) -> BipedResult:
    """The per-table result of a solve of ``problem`` (a phase or gait-event problem whose
    cost vector starts (kind, μ_t) with kind 0 for minimum time)."""
    value = run.value
    basin = value < problem.fail_value * (1 - problem.basin_epsilon)
    time_to_target = None
    if int(problem.cost[0]) == 0:
        with np.errstate(divide="ignore"):
            t = -np.log1p(-value.astype(np.float64)) / problem.cost[1]
        time_to_target = split(problem, np.where(basin, t, np.inf).astype(np.float32))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return BipedResult(split(problem, value), split(problem, policy),
                       split(problem, basin.astype(np.uint8)), time_to_target, run.rounds,
                       run.mean_change, run.max_change, run.converged, wall, run.samples,
                       peak, names)


__all__ = ["BipedResult", "Rounds", "initial_tables", "iterate", "result", "samples_per_round", "solve", "split"]
