"""The value-iteration sweep and the transition cache (Numba, parallel over states).

One backup, for a state x and candidate action u:

    x' = RK4(x, u, dt),   c = Σ_substeps C(x_k, u)·h
    discounted:  c + γ·I(V, x')                 (Stilman eq. 3)
    min-time:    e^(−dt)·I(V, x') + 1 − e^(−dt) (thesis eq. 3.7); 1 if x' leaves the box (3.8)

Kernels take the model's ``step`` as a first-class function with a fixed
signature, so they compile once (and are cached on disk) for every model. Sweeps are Jacobi: they read ``value`` and write ``value_new``.
"""

import numpy as np
from numba import njit, prange, types

from core.interpolation import interpolate, locate, state_at
from core.models.base import StepType

_f4 = types.float32[::1]
_f8 = types.float64[::1]
_i8 = types.int64[::1]
_u1 = types.uint8[::1]
_f8_2d = types.float64[:, ::1]
_f4_2d = types.float32[:, ::1]
_f4_3d = types.float32[:, :, ::1]

CHUNKS_PER_THREAD = 16


@njit(cache=True, error_model="numpy")
def _mix(z):
    """splitmix64 finaliser."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, error_model="numpy")
def uniform(seed, iteration, state, k):
    """A uniform draw in [0, 1) that depends only on its four integer arguments."""
    z = _mix(np.uint64(seed) + np.uint64(0x9E3779B97F4A7C15))
    z = _mix(z ^ np.uint64(iteration))
    z = _mix(z ^ np.uint64(state))
    z = _mix(z ^ np.uint64(k))
    return (z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always", error_model="numpy")
def transition(step, p, x, u, dt, substeps, lower, spacing, n, periodic, clamp, work, arrival,
               pos):
    """Simulate one step from ``x`` under ``u`` into ``arrival``; locate it in ``pos``.

    ``work`` is the model's (6, d) scratch. Returns (inside, step cost).
    """
    cost = step(x, u, p, dt, substeps, work, arrival)
    return locate(arrival, lower, spacing, n, periodic, clamp, pos), cost


@njit(cache=True, inline="always", error_model="numpy")
def candidate_value(value, inside, pos, step_cost, min_time, gamma, outside_value, decay,
                    n, periodic, strides, frac, offsets):
    """The backed-up value of one (state, action) pair whose arrival is ``pos``."""
    if min_time:
        if not inside:
            return 1.0
        return decay * interpolate(value, pos, n, periodic, strides, frac, offsets) + 1.0 - decay
    if not inside:
        return step_cost + gamma * outside_value
    return step_cost + gamma * interpolate(value, pos, n, periodic, strides, frac, offsets)


@njit(cache=True, error_model="numpy")
def _chunk_bounds(size, chunks, c):
    return c * size // chunks, (c + 1) * size // chunks


@njit(types.float64(_f4, _f4, _f4_2d, StepType, _f8, _f8, _f8, _i8, _i8, _i8,
                    _f8_2d, _f8, _f8, types.int64, types.int64, types.int64, types.int64,
                    types.float64, types.float64, types.int64, _u1, types.float64, types.int64,
                    types.int64),
      parallel=True, cache=True, error_model="numpy")
def sweep(value, value_new, policy, step, p, lower, spacing, n, periodic,
          strides, table, action_lower, action_upper, samples, seed, iteration, min_time, gamma,
          outside_value, clamp, target, dt, substeps, chunks):
    """One sweep simulating every candidate. Returns the max-norm change of the values.

    Candidates: every row of ``table`` and, when ``samples`` > 0, the action the
    state holds plus ``samples`` uniform draws in [action_lower, action_upper].
    """
    size = value.shape[0]
    d = lower.shape[0]
    m = action_lower.shape[0]
    decay = np.exp(-dt)
    residuals = np.zeros(chunks)
    for c in prange(chunks):
        start, stop = _chunk_bounds(size, chunks, c)
        x = np.empty(d)
        u = np.empty(m)
        best_u = np.empty(m)
        pos = np.empty(d)
        frac = np.empty(d)
        offsets = np.empty(d, dtype=np.int64)
        work = np.empty((6, d))
        arrival = np.empty(d)
        worst = 0.0
        for s in range(start, stop):
            if target[s]:
                value_new[s] = 0.0
                continue
            state_at(s, lower, spacing, n, x)
            best = np.inf
            for a in range(table.shape[0] + (samples + 1 if samples > 0 else 0)):
                if a < table.shape[0]:
                    for j in range(m):
                        u[j] = table[a, j]
                elif a == table.shape[0]:  # the incumbent action
                    for j in range(m):
                        u[j] = policy[s, j]
                else:
                    for j in range(m):
                        r = uniform(seed, iteration, s, (a - table.shape[0]) * m + j)
                        u[j] = action_lower[j] + r * (action_upper[j] - action_lower[j])
                inside, cost = transition(step, p, x, u, dt, substeps, lower,
                                          spacing, n, periodic, clamp, work, arrival, pos)
                v = candidate_value(value, inside, pos, cost, min_time, gamma, outside_value,
                                    decay, n, periodic, strides, frac, offsets)
                if v < best:
                    best = v
                    for j in range(m):
                        best_u[j] = u[j]
            value_new[s] = best
            for j in range(m):
                policy[s, j] = best_u[j]
            worst = max(worst, abs(best - value[s]))
        residuals[c] = worst
    return residuals.max()


@njit(types.void(StepType, _f8, _f8, _f8, _i8, _i8, _f8_2d, types.float64,
                 types.int64, types.int64, _f4_3d, _f4_2d, types.int64, types.int64, types.int64),
      parallel=True, cache=True, error_model="numpy")
def fill_transitions(step, p, lower, spacing, n, periodic, table, dt, substeps,
                     clamp, positions, costs, first, last, chunks):
    """Cache f̂ for states [first, last): arrival grid coordinates (NaN when outside) and
    step cost of every pair."""
    d = lower.shape[0]
    for c in prange(chunks):
        start, stop = _chunk_bounds(last - first, chunks, c)
        start += first
        stop += first
        x = np.empty(d)
        pos = np.empty(d)
        work = np.empty((6, d))
        arrival = np.empty(d)
        for s in range(start, stop):
            state_at(s, lower, spacing, n, x)
            for a in range(table.shape[0]):
                inside, cost = transition(step, p, x, table[a], dt, substeps,
                                          lower, spacing, n, periodic, clamp, work, arrival, pos)
                for i in range(d):
                    stored = np.float32(pos[i] if inside else np.nan)
                    if periodic[i] and stored >= n[i]:   # float32 rounded it up to n, point 0
                        stored = np.float32(0.0)
                    positions[s, a, i] = stored
                costs[s, a] = cost


@njit(types.float64(_f4, _f4, _f4_2d, _f4_3d, _f4_2d, _f8_2d, _i8, _i8, _i8, types.int64,
                    types.float64, types.float64, _u1, types.float64, types.int64),
      parallel=True, cache=True, error_model="numpy")
def sweep_cached(value, value_new, policy, positions, costs, table, n, periodic, strides,
                 min_time, gamma, outside_value, target, dt, chunks):
    """One sweep over the cached transitions of the exhaustive candidates."""
    size = value.shape[0]
    d = n.shape[0]
    m = table.shape[1]
    decay = np.exp(-dt)
    residuals = np.zeros(chunks)
    for c in prange(chunks):
        start, stop = _chunk_bounds(size, chunks, c)
        pos = np.empty(d)
        frac = np.empty(d)
        offsets = np.empty(d, dtype=np.int64)
        worst = 0.0
        for s in range(start, stop):
            if target[s]:
                value_new[s] = 0.0
                continue
            best = np.inf
            best_a = 0
            for a in range(table.shape[0]):
                for i in range(d):
                    pos[i] = positions[s, a, i]
                v = candidate_value(value, not np.isnan(pos[0]), pos, costs[s, a], min_time,
                                    gamma, outside_value, decay, n, periodic, strides, frac,
                                    offsets)
                if v < best:
                    best = v
                    best_a = a
            value_new[s] = best
            for j in range(m):
                policy[s, j] = table[best_a, j]
            worst = max(worst, abs(best - value[s]))
        residuals[c] = worst
    return residuals.max()
