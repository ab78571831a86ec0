"""Solving a gait-event problem: improvement sweeps of ``kernels.improve`` interleaved with the
continuous-time solver's evaluation sweeps over cached arrivals, until the mean absolute
change of a round falls below the tolerance."""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from core.biped import kernels as shared
from core.biped.gait_events import kernels
from core.biped.gait_events.problem import DIMS, GaitEventProblem, POLICY_COLUMNS
from core.biped.solver import BipedResult, chunk_count, iterate, result
from core.dp.problem import SweepProgress
from core.models.smm.event_map import SURFACES


def initial_tables(problem: GaitEventProblem, target: np.ndarray):
    value = np.full(problem.size, problem.fail_value, dtype=np.float32)
    value[target == 1] = 0.0
    policy = np.full((problem.size, len(POLICY_COLUMNS)), np.nan, dtype=np.float32)
    return value, policy


def solve(problem: GaitEventProblem, progress: Callable[[SweepProgress], None] | None = None,
          should_stop: Callable[[], bool] | None = None,
          initial: tuple[np.ndarray, np.ndarray] | None = None,
          start_round: int = 0) -> BipedResult:
    """Solve ``problem``; ``initial`` = (value, policy) resumes after ``start_round`` rounds.

    The result's tables are per surface (FA, SSI, SSA); its policy has the columns
    ``POLICY_COLUMNS`` (NaN where the surface has no such control or no candidate arrived).
    """
    started = time.perf_counter()
    target = problem.target_mask()
    value, policy = initial_tables(problem, target)
    if initial is not None:
        value = np.ascontiguousarray(initial[0], dtype=np.float32).reshape(problem.size).copy()
        policy = np.ascontiguousarray(initial[1], dtype=np.float32).reshape(policy.shape).copy()
    ret = np.full(problem.size, problem.fail_value, dtype=np.float32)
    arr_phase = np.full(problem.size, shared.NO_ARRIVAL, dtype=np.int8)
    arr_pos = np.zeros((problem.size, 5), dtype=np.float32)
    arr_cost = np.zeros(problem.size, dtype=np.float32)
    arr_decay = np.zeros(problem.size, dtype=np.float32)
    lowers, spacings, ns, strides = problem.kernel_arrays()
    offsets, bounds, chunks = problem.offsets, problem.control_bounds(), chunk_count(problem.size)

    def improve(value, value_new, rounds):
        kernels.improve(value, value_new, ret, policy, arr_phase, arr_pos, arr_cost, arr_decay,
                        problem.params, problem.cost, lowers, spacings, ns, strides, offsets,
                        DIMS, target, bounds, problem.stiffness_scale(), problem.samples,
                        problem.seed, rounds, chunks, problem.step, problem.max_interval,
                        problem.min_leg_length)

    def evaluate(value, value_new):
        shared.evaluate(value, value_new, arr_phase, arr_pos, arr_cost, arr_decay, ns, strides,
                        offsets, DIMS, target, chunks)

    run = iterate(problem, value, policy, improve, evaluate, problem.samples * problem.size,
                  start_round, progress, should_stop, started)
    return result(problem, run, policy, time.perf_counter() - started, SURFACES)


__all__ = ["initial_tables", "solve"]
