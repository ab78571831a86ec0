"""Cholesky solves for the small symmetric positive definite systems of the model (Numba)."""

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def cholesky(A, L):
    """Lower-triangular L with L Lᵀ = A (A is read only); a non-positive pivot gives NaNs."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        d = np.sqrt(s) if s > 0.0 else np.nan
        L[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
        for i in range(j):
            L[i, j] = 0.0


@njit(cache=True, error_model="numpy")
def cholesky_solve(L, b, out):
    """out = (L Lᵀ)⁻¹ b; ``out`` may alias ``b``."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
