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
        for i in range(d):
            tmp[i] = out[i] + 0.5 * h * k1[i]
        dynamics(tmp, u, p, k2)
        for i in range(d):
            tmp[i] = out[i] + 0.5 * h * k2[i]
        dynamics(tmp, u, p, k3)
        for i in range(d):
            tmp[i] = out[i] + h * k3[i]
        dynamics(tmp, u, p, k4)
        for i in range(d):
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
