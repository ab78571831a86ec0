"""Classic fourth-order Runge–Kutta with the action held constant (Numba kernels), and the
Jacobian of one such step."""

import numpy as np
from numba import njit


@njit(cache=True, inline="always", error_model="numpy")
def rk4(dynamics, x, u, p, h, substeps, k1, k2, k3, k4, tmp, out):
    """Integrate ẋ = dynamics(x, u) over ``substeps`` steps of ``h``; result in ``out``.

    ``k1..k4`` and ``tmp`` are scratch vectors of the state's length; ``out``
    may not alias ``x``.
    """
    d = x.shape[0]
    for i in range(d):
        out[i] = x[i]
    for _ in range(substeps):
        dynamics(out, u, p, k1)
        rk4_from(dynamics, out, k1, u, p, h, k2, k3, k4, tmp)


@njit(cache=True, inline="always", error_model="numpy")
def rk4_from(dynamics, x, k1, u, p, h, k2, k3, k4, tmp):
    """One RK4 step of ``h`` in place on ``x``, whose derivative k1 = dynamics(x) the caller
    has already evaluated."""
    d = x.shape[0]
    for i in range(d):
        tmp[i] = x[i] + 0.5 * h * k1[i]
    dynamics(tmp, u, p, k2)
    for i in range(d):
        tmp[i] = x[i] + 0.5 * h * k2[i]
    dynamics(tmp, u, p, k3)
    for i in range(d):
        tmp[i] = x[i] + h * k3[i]
    dynamics(tmp, u, p, k4)
    for i in range(d):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, inline="always", error_model="numpy")
def rk4_jacobian(rates, x, u, w, p, dt, out):
    """∂x'/∂v, v = (x, u, w), of one RK4 step of dt with u and w held, for a second-order
    system x = (q, q̇), ẋ = (q̇, q̈(x, u, w)), into ``out`` (len(x), len(v)).
    ``rates(x, u, w, p, A, qdd)`` writes q̈ and A = ∂q̈/∂v (len(q), len(v)) at a state. The
    four stages' Jacobians are chained: J_s = ∂f/∂x S_s + ∂f/∂(u, w), with S_s = ∂(stage
    state)/∂v."""
    n, d = x.shape[0], out.shape[1]
    half = n // 2
    stage, rate, qdd = x.copy(), np.empty(n), np.empty(half)
    S, J, total, A = np.zeros((n, d)), np.empty((n, d)), np.zeros((n, d)), np.empty((half, d))
    for i in range(n):
        S[i, i] = 1.0
    for s in range(4):
        rates(stage, u, w, p, A, qdd)
        for j in range(d):
            for i in range(half):
                J[i, j] = S[half + i, j]
            for r in range(half):
                v = A[r, j] if j >= n else 0.0
                for c in range(n):
                    v += A[r, c] * S[c, j]
                J[half + r, j] = v
        for i in range(half):
            rate[i], rate[half + i] = stage[half + i], qdd[i]
        weight = 2.0 if s == 1 or s == 2 else 1.0          # k1 + 2 k2 + 2 k3 + k4
        ahead = dt if s == 2 else 0.0 if s == 3 else 0.5 * dt   # the next stage's offset
        for i in range(n):
            stage[i] = x[i] + ahead * rate[i]
            for j in range(d):
                total[i, j] += weight * J[i, j]
                S[i, j] = (1.0 if i == j else 0.0) + ahead * J[i, j]
    for i in range(n):
        for j in range(d):
            out[i, j] = (1.0 if i == j else 0.0) + dt / 6.0 * total[i, j]


@njit(cache=True, inline="always", error_model="numpy")
def integrate(dynamics, running_cost, x, u, p, dt, substeps, work, out):
    """Advance ``x`` by ``dt`` in ``substeps`` RK4 steps into ``out``; return ∫ C dt.

    The running cost is summed at the start of each sub-step (left rule).
    ``work`` is a (6, d) scratch array.
    """
    h = dt / substeps
    cur = work[5]
    for i in range(x.shape[0]):
        cur[i] = x[i]
    cost = 0.0
    for _ in range(substeps):
        cost += running_cost(cur, u, p) * h
        rk4(dynamics, cur, u, p, h, 1, work[0], work[1], work[2], work[3], work[4], out)
        for i in range(x.shape[0]):
            cur[i] = out[i]
    return cost
