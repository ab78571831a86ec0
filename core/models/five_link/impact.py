"""Heel strike: the rigid impact of the swing foot and the exchange of the legs."""

import numpy as np
from numba import njit

from core.linear_solve import solve
from core.models.five_link.dynamics import (N, com_lever, foot_lever, mass_matrix,
                                            point_jacobian)
from core.models.five_link.params import MASS


@njit(cache=True, error_model="numpy")
def relabel(x, out):
    """Swap the roles of the legs: the swing leg becomes the stance leg.

    In absolute angles the swap only reverses the chain (φ1..φ5 → φ5..φ1: the swing shank
    read from its foot upwards is the new stance shank), which in the relative coordinates is
    q1' = q1 + … + q5, q2' = −q5, q3' = −q4, q4' = −q3, q5' = −q2; the same for q̇. The map is
    its own inverse. ``out`` may alias ``x``.
    """
    for o in (0, N):
        q1, q2, q3, q4, q5 = x[o], x[o + 1], x[o + 2], x[o + 3], x[o + 4]
        out[o] = q1 + q2 + q3 + q4 + q5
        out[o + 1] = -q5
        out[o + 2] = -q4
        out[o + 3] = -q3
        out[o + 4] = -q2


@njit(cache=True, error_model="numpy")
def impact_extended(x, p, sol):
    """The impact in extended coordinates, not relabelled: ``sol`` (9,) gets q̇⁺ (5), the
    old stance foot's velocity ṗ⁺ (2) and the impulse F on the swing foot (2)."""
    q, qd = x[:N], x[N:]
    total = 0.0
    for i in range(N):
        total += p[MASS + i]
    M = np.empty((N, N))
    mass_matrix(q, p, M)
    Jc = np.empty((2, N))
    point_jacobian(q, p, com_lever(p), Jc)
    Jf = np.empty((2, N))
    point_jacobian(q, p, foot_lever(p), Jf)
    n = N + 2 + 2
    K = np.zeros((n, n))
    rhs = np.zeros(n)
    for r in range(N):
        for c in range(N):
            K[r, c] = M[r, c]
        for c in range(2):       # the cross terms: translating the foot moves every mass
            K[r, N + c] = total * Jc[c, r]
            K[N + c, r] = total * Jc[c, r]
    K[N, N] = K[N + 1, N + 1] = total
    for r in range(N + 2):
        for c in range(N):
            rhs[r] += K[r, c] * qd[c]
    for c in range(2):
        for a in range(N):
            K[a, N + 2 + c] = -Jf[c, a]
            K[N + 2 + c, a] = Jf[c, a]
        K[N + c, N + 2 + c] = -1.0
        K[N + 2 + c, N + c] = 1.0
    solve(K, rhs, sol)


@njit(cache=True, error_model="numpy")
def impact(x, p, out):
    """Post-impact state, relabelled so that the new stance leg is the old swing leg.

    Standard rigid, perfectly inelastic impact (Hurmuzlu & Marghitu; Grizzle et al. 2001):
    in extended coordinates q_e = (q, p_x, p_z), where (p_x, p_z) is the stance foot's
    position, the impulse F at the swing foot gives

        D_e (q̇_e⁺ − q̇_e⁻) = E₂ᵀ F,   E₂ q̇_e⁺ = 0,

    with D_e the extended mass matrix, E₂ = ∂(swing foot)/∂q_e = [J_foot, I₂] and
    q̇_e⁻ = (q̇⁻, 0, 0). The old stance foot takes no impulse and lifts off; the new one
    does not slip or bounce. The configuration does not change in the impact, so the
    result is (relabel(q), relabel(q̇⁺)). Impulsive torques at the joints are not modelled.
    Returns the impulse (F_x, F_z) on the new stance foot (F_z > 0 for a valid strike).
    """
    sol = np.empty(N + 4)
    impact_extended(x, p, sol)
    q = x[:N]
    post = np.empty(2 * N)
    for i in range(N):
        post[i] = q[i]
        post[N + i] = sol[i]
    relabel(post, out)
    return sol[N + 2], sol[N + 3]

