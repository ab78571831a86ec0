"""Closed-loop rollouts of a solved DP problem.

At every step the controller picks the candidate action whose one-step
backup on the value table is lowest (the same backup the solver used), then
the model is integrated with RK4 for dt. In sampling mode, where the solver
had no fixed candidates, the lookahead uses a 21-point grid per action axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange, types

from core.dp.kernels import candidate_value, transition
from core.dp.problem import ActionSet, DPProblem
from core.models.base import StepType

LOOKAHEAD_DIVISIONS = 21

_f4 = types.float32[::1]
_f8 = types.float64[::1]
_i8 = types.int64[::1]
_f8_2d = types.float64[:, ::1]
_f8_3d = types.float64[:, :, ::1]


@dataclass
class Rollout:
    """Trajectories from several initial states.

    Attributes:
        time: (steps + 1,) seconds.
        states: (k, steps + 1, d) states along each trajectory.
        actions: (k, steps, m) actions applied.
        costs: (k, steps) running cost integrated over each step.
    """

    time: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    costs: np.ndarray


@njit(types.void(_f4, StepType, _f8, _f8, _f8, _i8, _i8, _i8, _f8_2d,
                 types.int64, types.float64, types.float64, types.int64, types.float64,
                 types.int64, _f8_3d, _f8_3d, _f8_2d),
      parallel=True, cache=True, error_model="numpy")
def _greedy_rollouts(value, step, p, lower, spacing, n, periodic, strides,
                     table, min_time, gamma, outside_value, clamp, dt, substeps, states, actions,
                     costs):
    d = lower.shape[0]
    m = table.shape[1]
    decay = np.exp(-dt)
    for k in prange(states.shape[0]):
        pos = np.empty(d)
        frac = np.empty(d)
        offsets = np.empty(d, dtype=np.int64)
        work = np.empty((6, d))
        arrival = np.empty(d)
        for t in range(actions.shape[1]):
            x = states[k, t]
            best, best_a = np.inf, 0
            for a in range(table.shape[0]):
                inside, c = transition(step, p, x, table[a], dt, substeps, lower, spacing, n,
                                       periodic, clamp, work, arrival, pos)
                v = candidate_value(value, inside, pos, c, min_time, gamma, outside_value, decay,
                                    n, periodic, strides, frac, offsets)
                if v < best:
                    best, best_a = v, a
            u = table[best_a]
            for j in range(m):
                actions[k, t, j] = u[j]
            costs[k, t] = step(x, u, p, dt, substeps, work, states[k, t + 1])


def lookahead_actions(actions: ActionSet) -> np.ndarray:
    """The candidates the rollout controller compares at each step."""
    if not actions.samples:
        return actions.table()
    grid = ActionSet(actions.lower, actions.upper, (LOOKAHEAD_DIVISIONS,) * actions.dim)
    return grid.table()


def rollout(problem: DPProblem, value: np.ndarray, initial_states: np.ndarray,
            steps: int) -> Rollout:
    """Simulate ``steps`` steps of dt from each row of ``initial_states`` (k, d)."""
    x0 = np.ascontiguousarray(initial_states, dtype=np.float64)
    if x0.ndim != 2 or x0.shape[1] != problem.grid.ndim:
        raise ValueError(f"initial states must be (k, {problem.grid.ndim}), got {x0.shape}")
    if steps < 1:
        raise ValueError("steps must be >= 1")
    k, d, m = x0.shape[0], problem.grid.ndim, problem.model.action_dim
    states = np.zeros((k, steps + 1, d))
    states[:, 0] = x0
    actions = np.zeros((k, steps, m))
    costs = np.zeros((k, steps))
    lower, spacing, n, periodic, strides = problem.grid.kernel_arrays()
    min_time, gamma, outside, clamp = problem.backup_constants()
    flat = np.ascontiguousarray(value, dtype=np.float32).ravel()
    _greedy_rollouts(flat, problem.model.step, problem.model.params, lower, spacing, n, periodic, strides,
                     lookahead_actions(problem.actions), min_time, gamma, outside,
                     clamp, problem.dt, problem.substeps, states, actions, costs)
    return Rollout(np.arange(steps + 1) * problem.dt, states, actions, costs)
