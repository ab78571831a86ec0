"""The same value-iteration sweep in plain, vectorised NumPy (float64).

Written from the equations, sharing no code with the Numba kernels: it is the
oracle the tests check the kernels against and the baseline the benchmarks
measure them against.
"""

from __future__ import annotations

import numpy as np

from core.dp.problem import DPProblem
from core.grid import EDGE, Grid


def rk4(f, x: np.ndarray, u: np.ndarray, h: float, substeps: int) -> np.ndarray:
    for _ in range(substeps):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def locate(grid: Grid, x: np.ndarray, clamp: bool) -> tuple[np.ndarray, np.ndarray]:
    """Fractional grid coordinates (k, d) of points x (k, d) and whether each is inside."""
    lower = np.asarray(grid.lower)
    n = np.asarray(grid.divisions, dtype=np.float64)
    periodic = np.asarray(grid.periodic)
    k = (x - lower) / grid.spacing
    k = np.where(periodic, np.mod(k, n), k)
    k = np.where(periodic & (k >= n), 0.0, k)
    outside = ~periodic & ((k < 0) | (k > n - 1))
    inside = (~outside.any(axis=1) | clamp) & np.isfinite(k).all(axis=1)
    k = np.where(periodic, k, np.clip(k, 0.0, n - 1))
    k = np.where(np.isfinite(k), k, 0.0)
    return k, inside


def interpolate(grid: Grid, table: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Multilinear interpolation of ``table`` (grid.shape) at grid coordinates pos (k, d)."""
    d = grid.ndim
    n = np.asarray(grid.divisions)
    periodic = np.asarray(grid.periodic)
    base = np.floor(pos).astype(np.int64)
    base = np.where(~periodic & (base >= n - 1), n - 2, base)
    frac = pos - base
    out = np.zeros(len(pos))
    for corner in range(2 ** d):
        bits = np.array([(corner >> i) & 1 for i in range(d)])
        idx = np.where(periodic, (base + bits) % n, base + bits)
        weight = np.prod(np.where(bits == 1, frac, 1.0 - frac), axis=1)
        out += weight * table[tuple(idx.T)]
    return out


def target_states(problem: DPProblem) -> np.ndarray:
    """(size,) bool, grid points inside the min-time target."""
    if not problem.min_time:
        return np.zeros(problem.grid.size, dtype=bool)
    pts = problem.grid.points()
    tol = EDGE * problem.grid.spacing           # an edge meant to sit on a point holds it
    lo, hi = np.asarray(problem.cost.target_lower), np.asarray(problem.cost.target_upper)
    grid = problem.grid
    period = np.asarray(grid.upper) - np.asarray(grid.lower)
    # a periodic coordinate moved by whole periods to the copy nearest the box's middle
    middle = (lo + hi) / 2
    wrapped = pts - np.round((pts - middle) / period) * period
    pts = np.where(np.asarray(grid.periodic), wrapped, pts)
    return np.all((pts >= lo - tol) & (pts <= hi + tol), axis=1)


def backups(problem: DPProblem, value: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """(size, c) backed-up value of every state under each of its c candidate actions.

    ``candidates`` is (c, m), shared by all states, or (size, c, m), per state.
    """
    grid, model = problem.grid, problem.model
    x = grid.points()
    table = np.asarray(value, dtype=np.float64).reshape(grid.shape)
    per_state = candidates.ndim == 3
    count = candidates.shape[1] if per_state else candidates.shape[0]
    min_time, gamma, outside_value, clamp = problem.backup_constants()
    h = problem.dt / problem.substeps
    out = np.empty((grid.size, count))
    for a in range(count):
        u = candidates[:, a] if per_state else np.broadcast_to(candidates[a], (grid.size, model.action_dim))
        cost = np.zeros(grid.size)
        xs = x
        for _ in range(problem.substeps):
            cost += model.reference_cost(xs, u) * h
            xs = rk4(model.reference_dynamics, xs, u, h, 1)
        pos, inside = locate(grid, xs, bool(clamp))
        v = interpolate(grid, table, pos)
        if min_time:
            decay = np.exp(-problem.dt)
            out[:, a] = np.where(inside, decay * v + 1.0 - decay, 1.0)
        else:
            out[:, a] = cost + gamma * np.where(inside, v, outside_value)
    return out


def sweep(problem: DPProblem, value: np.ndarray, candidates: np.ndarray):
    """One Jacobi sweep: (new value (size,), chosen candidate index (size,), residual)."""
    q = backups(problem, value, candidates)
    choice = np.argmin(q, axis=1)
    new = q[np.arange(len(q)), choice]
    new[target_states(problem)] = 0.0
    return new, choice, float(np.max(np.abs(new - np.asarray(value, dtype=np.float64).ravel())))
