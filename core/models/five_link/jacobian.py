"""The five-link biped's analytic F_v: ∂q̈/∂(x, u, w) of the single-support dynamics, chained
through ``step``'s RK4 stages (``core.integration.rk4_jacobian``).

In the links' absolute angles φ = T q (partial sums), M q̈ + h = Q reads Tᵀ (M_φ φ̈ + h_φ) = Q
with M_φ[j, k] = C_jk cos(φ_j − φ_k) + δ_jk I_j and h_φ[j] = Σ_k C_jk sin(φ_j − φ_k) φ̇_k² −
g lever_j sin φ_j (``dynamics``). So, with q̈ held,

    ∂q̈/∂q_a = −M⁻¹ Tᵀ Σ_{l ≥ a} ∂(M_φ φ̈ + h_φ)/∂φ_l,
    ∂q̈/∂q̇_a = −M⁻¹ (Tᵀ Σ_{l ≥ a} ∂h_φ/∂φ̇_l + μ_a e_a),

since q_a turns every φ_l with l ≥ a, and ∂q̈/∂u, ∂q̈/∂w are M⁻¹'s columns of the joints they
act on.
"""

import numpy as np
from numba import njit

from core.integration import rk4_jacobian
from core.linear_solve import solve
from core.models.five_link.dynamics import (DYNAMICS_ROWS, FORCE_ROW, N, absolute_angles,
                                            equations)
from core.models.five_link.params import FRICTION, GRAVITY


@njit(cache=True, error_model="numpy")
def _inverse(M, out, scratch):
    """out = M⁻¹, column by column (``solve`` on copies in ``scratch`` (N + 1, N))."""
    column = np.empty(N)
    for c in range(N):
        for r in range(N):
            for k in range(N):
                scratch[r, k] = M[r, k]
            scratch[N, r] = 1.0 if r == c else 0.0
        solve(scratch[:N], scratch[N], column)
        for r in range(N):
            out[r, c] = column[r]


@njit(cache=True, error_model="numpy")
def _times(inverse, b, sign, out):
    """out = sign · M⁻¹ b."""
    for r in range(N):
        total = 0.0
        for c in range(N):
            total += inverse[r, c] * b[c]
        out[r] = sign * total


@njit(cache=True, error_model="numpy")
def _angle_terms(phi, phid, phidd, p, C, cosd, sind, lever, rq, rqd):
    """rq[:, l] = ∂(M_φ φ̈ + h_φ)/∂φ_l and rqd[:, l] = ∂h_φ/∂φ̇_l at φ̈ held."""
    for l in range(N):
        for j in range(N):
            rq[j, l] = C[j, l] * (sind[j, l] * phidd[l] - cosd[j, l] * phid[l] * phid[l])
            rqd[j, l] = 2.0 * C[j, l] * sind[j, l] * phid[l]
        own = -p[GRAVITY] * lever[l] * np.cos(phi[l])
        for k in range(N):
            own += C[l, k] * (cosd[l, k] * phid[k] * phid[k] - sind[l, k] * phidd[k])
        rq[l, l] += own


@njit(cache=True, error_model="numpy")
def _pulled_back(r, a, out):
    """Tᵀ Σ_{l ≥ a} r[:, l]: the row sums from each row down (Tᵀ) of the columns from a on."""
    total = 0.0
    for j in range(N - 1, -1, -1):
        for l in range(a, N):
            total += r[j, l]
        out[j] = total


@njit(cache=True, error_model="numpy")
def rates(x, u, w, p, A, qdd):
    """q̈ into ``qdd`` and ∂q̈/∂(x, u, w) into A (5, 14 + len(w))."""
    work, M, scratch = np.empty((DYNAMICS_ROWS, N)), np.empty((N, N)), np.empty((N + 1, N))
    equations(x, u, w, p, work, M)
    C, cosd, sind = work[N:2 * N], work[4 * N:5 * N], work[5 * N:6 * N]
    lever, phi, phid, f = work[6 * N], work[6 * N + 1], work[6 * N + 2], work[FORCE_ROW]
    inverse, b = np.empty((N, N)), np.empty(N)
    _inverse(M, inverse, scratch)
    _times(inverse, f, 1.0, qdd)
    phidd, rq, rqd = np.empty(N), np.empty((N, N)), np.empty((N, N))
    absolute_angles(qdd, phidd)
    _angle_terms(phi, phid, phidd, p, C, cosd, sind, lever, rq, rqd)
    for j in range(A.shape[1]):
        if j < 2 * N:
            _pulled_back(rq if j < N else rqd, j % N, b)
            if j > N:
                b[j - N] += p[FRICTION + j - N - 1]
            _times(inverse, b, -1.0, A[:, j])
        else:                   # u_1..u_4 on joints 1..4, then w_0..w_4 on joints 0..4
            joint = j - 2 * N + 1 if j < 2 * N + 4 else j - 2 * N - 4
            for r in range(N):
                A[r, j] = inverse[r, joint]


@njit(cache=True, error_model="numpy")
def jacobian(x, u, w, p, dt, out):
    """F_v of ``step`` at v = (x, u, w), analytic, into ``out`` (10, 14 + len(w))."""
    rk4_jacobian(rates, x, u, w, p, dt, out)


__all__ = ["jacobian", "rates"]
