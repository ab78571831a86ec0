"""The impact map Δ: the swing foot strikes the ground, and the legs exchange their roles."""

import numpy as np
from numba import njit

from core.models.rabbit.dynamics import (N, extended_mass_matrix, point_jacobian,
                                         swing_foot_lever, to_ground)
from core.models.rabbit.linalg import cholesky, cholesky_solve


@njit(cache=True, error_model="numpy")
def relabel(x, out):
    """Exchange the legs: (q1, q2, q3, q4, q5) → (q2, q1, q4, q3, q5), the same for q̇.

    The hips and knees are relative angles and q5 the torso's, so the exchange is a swap; it
    is its own inverse. ``out`` may alias ``x``.
    """
    for o in (0, N):
        q1, q2, q3, q4, q5 = x[o], x[o + 1], x[o + 2], x[o + 3], x[o + 4]
        out[o], out[o + 1], out[o + 2], out[o + 3], out[o + 4] = q2, q1, q4, q3, q5


@njit(cache=True, error_model="numpy")
def impact_extended(x, p, sol):
    """The impact in extended coordinates, not relabelled.

    Rigid, perfectly inelastic impact (Westervelt et al. 2007, Sec. 3.4.2): with
    q_e = (q, x₁, z₁), q̇_e⁻ = (q̇⁻, 0, 0) and E₂ = [J_swing, I₂] the Jacobian of the swing foot,

        D_e (q̇_e⁺ − q̇_e⁻) = E₂ᵀ F₂,   E₂ q̇_e⁺ = 0,

    solved as F₂ = −(E₂ D_e⁻¹ E₂ᵀ)⁻¹ E₂ q̇_e⁻ (D_e is positive definite). ``sol`` (9,) gets
    q̇⁺ (5), the old stance foot's velocity (ẋ₁, ż₁)⁺ (2) and the impulse F₂ on the striking
    foot in world axes (2). Impulsive joint torques are not modelled.
    """
    n = N + 2
    w = np.empty(2 * n * n)              # D_e, then its Cholesky factor
    extended_mass_matrix(x[:N], p, w[:n * n].reshape((n, n)))
    cholesky(w, 0, n * n, n)
    lever = np.empty(N)
    swing_foot_lever(p, lever)
    Js = np.empty((2, N))
    point_jacobian(x[:N], lever, Js)
    Y = np.empty((2, n))             # rows: D_e⁻¹ E₂ᵀ, one column of it per row
    for c in range(2):
        for a in range(N):
            Y[c, a] = Js[c, a]
        Y[c, N], Y[c, N + 1] = 0.0, 0.0
        Y[c, N + c] = 1.0
        cholesky_solve(w, n * n, n, Y[c], 0)
    # S = E₂ D_e⁻¹ E₂ᵀ (2×2) and the pre-impact swing-foot velocity E₂ q̇_e⁻ = J_swing q̇⁻
    S = np.empty((2, 2))
    v = np.zeros(2)
    for r in range(2):
        for c in range(2):
            s = Y[c, N + r]
            for a in range(N):
                s += Js[r, a] * Y[c, a]
            S[r, c] = s
        for a in range(N):
            v[r] += Js[r, a] * x[N + a]
    det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    fx = -(S[1, 1] * v[0] - S[0, 1] * v[1]) / det
    fz = -(-S[1, 0] * v[0] + S[0, 0] * v[1]) / det
    for a in range(n):
        sol[a] = (x[N + a] if a < N else 0.0) + Y[0, a] * fx + Y[1, a] * fz
    sol[n], sol[n + 1] = fx, fz


@njit(cache=True, error_model="numpy")
def impact(x, p, out):
    """Δ: the post-impact state, relabelled so that the old swing leg is the new stance leg.

    The configuration does not change in the impact, so ``out`` is relabel((q, q̇⁺)).
    Returns (F_T, F_N, v_T, v_N): the impulse (N s) on the new stance foot and the velocity
    of the old stance foot just after the impact, tangential and normal to the ground. A
    valid strike has F_N ≥ 0 (the ground pushes) and v_N ≥ 0 (the old stance foot lifts off).
    ``out`` may alias ``x``.
    """
    sol = np.empty(N + 4)
    impact_extended(x, p, sol)
    post = np.empty(2 * N)
    for i in range(N):
        post[i] = x[i]
        post[N + i] = sol[i]
    relabel(post, out)
    ft, fn = to_ground(p, sol[N + 2], sol[N + 3])
    vt, vn = to_ground(p, sol[N], sol[N + 1])
    return ft, fn, vt, vn
