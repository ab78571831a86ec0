"""Bezier polynomials of the virtual constraints (Anjidani et al. 2017, Sec. 3 and App. B).

g(s) is the Bernstein basis of degree L, g_m(s) = L!/(m!(L−m)!) s^m (1−s)^(L−m); a joint's
desired angle is g(s)ᵀθ_d. Outside [0, 1] the polynomials extrapolate.
"""

import numpy as np

from core.no_refcount import no_refcount


@no_refcount
def basis(L, s, w, o):
    """g(s), ∂g/∂s and ∂²g/∂s² (each L+1 long) into w[o:], w[o + L+1:] and w[o + 2(L+1):],
    from the degree-L, L−1 and L−2 bases.

    De Casteljau's recursion raises the degree in place in g; on the way, the degree
    L−2 and L−1 bases give ∂²g/∂s² = L(L−1) Δ²b_{L−2} and ∂g/∂s = L Δb_{L−1}.
    """
    g, dg, ddg = o, o + L + 1, o + 2 * (L + 1)
    for m in range(L + 1):
        w[g + m] = w[dg + m] = w[ddg + m] = 0.0
    w[g] = 1.0
    t = 1.0 - s
    for k in range(L + 1):
        if k > 0:      # one degree up, in place from the top; + 0.0: the missing neighbour
            w[g + k] = s * w[g + k - 1] + 0.0
            for m in range(k - 1, 0, -1):
                w[g + m] = s * w[g + m - 1] + t * w[g + m]
            w[g] = 0.0 + t * w[g]
        if k == L - 2:
            for m in range(L + 1):
                a = w[g + m - 2] if m >= 2 else 0.0
                b = w[g + m - 1] if 1 <= m <= L - 1 else 0.0
                c = w[g + m] if m <= L - 2 else 0.0
                w[ddg + m] = L * (L - 1) * (a - 2.0 * b + c)
        elif k == L - 1:
            for m in range(L + 1):
                hi = w[g + m - 1] if m > 0 else 0.0
                lo = w[g + m] if m < L else 0.0
                w[dg + m] = L * (hi - lo)


def elevate(theta: np.ndarray, degree: int) -> np.ndarray:
    """The same polynomials as coefficients of a higher ``degree`` (exact degree elevation)."""
    theta = np.asarray(theta, dtype=np.float64)
    L = theta.shape[-1] - 1
    if degree < L:
        raise ValueError(f"cannot lower a degree-{L} Bezier polynomial to degree {degree}")
    for k in range(L, degree):
        prev = theta
        m = np.arange(k + 2)
        theta = np.empty(prev.shape[:-1] + (k + 2,))
        theta[..., 0], theta[..., -1] = prev[..., 0], prev[..., -1]
        w = m[1:-1] / (k + 1)
        theta[..., 1:-1] = w * prev[..., :-1] + (1 - w) * prev[..., 1:]
    return theta
