"""Cholesky solves for the small symmetric positive definite systems of the model (Numba).

The matrices live row-major in flat scratch vectors at given offsets, so that the hot kernels
index one vector instead of making a view per matrix (see ``dynamics``' scratch layout).
"""

import numpy as np

from core.no_refcount import no_refcount


@no_refcount
def cholesky(w, a, l, n):
    """Lower-triangular L with L Lᵀ = A: the n×n A at w[a:], L written at w[l:] (A is read
    only); a non-positive pivot gives NaNs."""
    for j in range(n):
        s = w[a + n * j + j]
        for k in range(j):
            s -= w[l + n * j + k] * w[l + n * j + k]
        d = np.sqrt(s) if s > 0.0 else np.nan
        w[l + n * j + j] = d
        for i in range(j + 1, n):
            t = w[a + n * i + j]
            for k in range(j):
                t -= w[l + n * i + k] * w[l + n * j + k]
            w[l + n * i + j] = t / d
        for i in range(j):
            w[l + n * i + j] = 0.0


@no_refcount
def cholesky_solve(w, l, n, v, o):
    """v[o:o+n] ← (L Lᵀ)⁻¹ v[o:o+n] in place, with the factor L at w[l:]."""
    for i in range(n):
        s = v[o + i]
        for k in range(i):
            s -= w[l + n * i + k] * v[o + k]
        v[o + i] = s / w[l + n * i + i]
    for i in range(n - 1, -1, -1):
        s = v[o + i]
        for k in range(i + 1, n):
            s -= w[l + n * k + i] * v[o + k]
        v[o + i] = s / w[l + n * i + i]
