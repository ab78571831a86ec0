"""Classic fourth-order Runge–Kutta with the action held constant (Numba kernel)."""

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
