"""Linear time-invariant system ẋ = A x + B u with quadratic cost xᵀQx + uᵀRu.

Any A (n×n, n ≤ 6) and B (n×m) the user supplies; Q and R default to identity
matrices when left empty. Packed parameters: [n, m, A, B, Q, R], row-major.
"""

import numpy as np
from numba import njit

from core.grid import MAX_DIMENSIONS
from core.integration import integrate
from core.models.base import (COST_SIGNATURE, DYNAMICS_SIGNATURE, STEP_SIGNATURE, Model,
                               ModelInstance, Param)


@njit(DYNAMICS_SIGNATURE, cache=True, error_model="numpy")
def dynamics(x, u, p, dx):
    n = int(p[0])
    m = int(p[1])
    a = 2
    b = a + n * n
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += p[a + i * n + j] * x[j]
        for j in range(m):
            s += p[b + i * m + j] * u[j]
        dx[i] = s


@njit(COST_SIGNATURE, cache=True, error_model="numpy")
def running_cost(x, u, p):
    n = int(p[0])
    m = int(p[1])
    q = 2 + n * n + n * m
    r = q + n * n
    c = 0.0
    for i in range(n):
        for j in range(n):
            c += x[i] * p[q + i * n + j] * x[j]
    for i in range(m):
        for j in range(m):
            c += u[i] * p[r + i * m + j] * u[j]
    return c


@njit(STEP_SIGNATURE, cache=True, error_model="numpy")
def step(x, u, p, dt, substeps, work, out):
    return integrate(dynamics, running_cost, x, u, p, dt, substeps, work, out)


def _matrix(name: str, value, shape=None) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2:
        raise ValueError(f"linear parameter '{name}' must be a matrix (list of rows), "
                         f"got {arr.ndim} dimension(s)")
    if shape is not None and arr.shape != shape:
        raise ValueError(f"linear parameter '{name}' must be {shape[0]}x{shape[1]}, "
                         f"got {arr.shape[0]}x{arr.shape[1]}")
    return arr


def _build(v: dict) -> ModelInstance:
    a = _matrix("A", v["A"])
    n = a.shape[0]
    if a.shape != (n, n) or not 1 <= n <= MAX_DIMENSIONS:
        raise ValueError(f"linear parameter 'A' must be square with 1 to {MAX_DIMENSIONS} rows, "
                         f"got {a.shape[0]}x{a.shape[1]}")
    b = _matrix("B", v["B"])
    if b.shape[0] != n or b.shape[1] < 1:
        raise ValueError(f"linear parameters 'A' ({n}x{n}) and 'B' ({b.shape[0]}x{b.shape[1]}) "
                         f"do not match: B needs one row per state of A ({n}) and at least "
                         "one column")
    m = b.shape[1]
    q = np.eye(n) if np.size(v["Q"]) == 0 else _matrix("Q", v["Q"], (n, n))
    r = np.eye(m) if np.size(v["R"]) == 0 else _matrix("R", v["R"], (m, m))
    for name, w in (("Q", q), ("R", r)):   # a negative cost would reward leaving the grid
        if np.linalg.eigvalsh((w + w.T) / 2).min() < -1e-12 * max(1.0, np.abs(w).max()):
            raise ValueError(f"linear parameter '{name}' must be positive semi-definite")
    params = np.concatenate([[n, m], a.ravel(), b.ravel(), q.ravel(), r.ravel()]).astype(np.float64)
    values = {"A": a.tolist(), "B": b.tolist(), "Q": q.tolist(), "R": r.tolist()}
    return ModelInstance(
        name="linear", state_dim=n, action_dim=m, params=params,
        dynamics=dynamics, running_cost=running_cost, step=step,
        state_names=tuple(f"x{i}" for i in range(n)), state_units=("",) * n,
        action_names=tuple(f"u{i}" for i in range(m)), action_units=("",) * m,
        periodic=(False,) * n, values=values,
        reference_dynamics=lambda x, u: x @ a.T + u @ b.T,
        reference_cost=lambda x, u: np.einsum("ki,ij,kj->k", x, q, x) + np.einsum("ki,ij,kj->k", u, r, u),
        state_bounds=((-3.0,) * n, (3.0,) * n), action_bounds=((-1.0,) * m, (1.0,) * m))


MODEL = Model(
    name="linear",
    description="Linear system dx/dt = A x + B u (state dimension up to 6) with running cost "
                "x'Qx + u'Ru for discounted problems.",
    params=(
        Param("A", [[0.0, 1.0], [0.0, 0.0]], "state matrix, n x n"),
        Param("B", [[0.0], [1.0]], "input matrix, n x m"),
        Param("Q", [], "state cost weight, n x n (empty: identity)"),
        Param("R", [], "action cost weight, m x m (empty: identity)"),
    ),
    build=_build,
)
