"""The hybrid zero dynamics of a gait (Westervelt et al. 2003; Anjidani et al. 2017, Sec. 7.1).

On the constraint surface q_b = h_d(z) the robot has one degree of freedom, z = c q. With
σ = D₅(q) q̇ the momentum conjugate to the cyclic q5 (the angular momentum about the stance
foot), q̇ = (∂q/∂z) ż gives σ = I(z) ż with I(z) = D₅(q(z)) ∂q/∂z, and σ̇ = κ₂(z), the gravity
and F_ext torque on q5. So ζ = ½σ² obeys dζ/dz = I(z) κ₂(z):

    ζ(z) = ζ⁻ − V_zero(z),   V_zero(z) = −∫_{z⁺}^{z} I κ₂ dz'.

The impact maps σ⁻ to σ⁺ = δ_zero σ⁻, so ζ⁺ = δ²_zero ζ⁻, and a periodic orbit exists if
CR = V_zero(z⁻) δ²/(1 − δ²) + V_zero^MAX < 0 (NEC4); it is exponentially stable if
0 < δ² < 1 (NEC5). V_zero is tabulated once per gait (``table``) and read per impact.
"""

import numpy as np
from numba import njit

from core.models.rabbit.dynamics import N, T_D, T_F, T_H, TERMS_WORK, mass_matrix, terms
from core.models.rabbit.hzd import C, MAX_DEGREE, NB, ZM, ZP, desired
from core.models.rabbit.impact import impact
from core.no_refcount import no_refcount

TABLE = 49          # nodes of the V_zero table (Simpson on each interval)
WIDEN = 0.5         # the table spans the design's [z⁺, z⁻] widened by this share each side
SURFACE_WORK = 3 * NB + 3 * (MAX_DEGREE + 1)
INTEGRAND_WORK = 3 * N + TERMS_WORK + SURFACE_WORK


@njit(cache=True, error_model="numpy")
def surface(ctrl, z, q, dq):
    """q(z) and ∂q/∂z on the constraint surface; q5 follows from z = c q."""
    _surface(ctrl, z, q, dq, np.empty(SURFACE_WORK))


@no_refcount
def _surface(ctrl, z, q, dq, work):
    """``surface`` with SURFACE_WORK scratch numbers."""
    s = (z - ctrl[ZP]) / (ctrl[ZM] - ctrl[ZP])
    desired(ctrl, s, work, 0)           # h_d at work[0:], h_d' at work[NB:]
    rest, drest = 0.0, 0.0
    for d in range(NB):
        q[d], dq[d] = work[d], work[NB + d]
        rest += C[d] * work[d]
        drest += C[d] * work[NB + d]
    q[N - 1] = (z - rest) / C[N - 1]
    dq[N - 1] = (1.0 - drest) / C[N - 1]


@njit(cache=True, error_model="numpy")
def integrand(ctrl, p, z):
    """I(z) κ₂(z): at rest, H₅ is q5's gravity torque and F₅ its share of J_topᵀF_ext."""
    return _integrand(ctrl, p, z, np.empty(INTEGRAND_WORK))


@no_refcount
def _integrand(ctrl, p, z, work):
    """``integrand`` with INTEGRAND_WORK scratch numbers."""
    x, dq = work[0:2 * N], work[2 * N:3 * N]     # x = (q(z), 0): at rest
    o = 3 * N
    _surface(ctrl, z, x[:N], dq, work[o + TERMS_WORK:])
    x[N:] = 0.0
    terms(x, p, work, o)
    inertia = 0.0
    for a in range(N):
        inertia += work[o + T_D + N * (N - 1) + a] * dq[a]
    return inertia * (work[o + T_F + N - 1] - work[o + T_H + N - 1])


@njit(cache=True, error_model="numpy")
def table(ctrl, p, zs, V):
    """zs: TABLE nodes over the widened design range; V = −∫_{zs[0]}^{z} I κ₂ (Simpson's rule
    on each interval)."""
    span = ctrl[ZM] - ctrl[ZP]
    lo = ctrl[ZP] - WIDEN * span
    hi = ctrl[ZM] + WIDEN * span
    prev = 0.0
    work = np.empty(INTEGRAND_WORK)
    for i in range(TABLE):
        zs[i] = lo + (hi - lo) * i / (TABLE - 1)
        f = _integrand(ctrl, p, zs[i], work)
        if i == 0:
            V[i] = 0.0
        else:
            mid = _integrand(ctrl, p, 0.5 * (zs[i - 1] + zs[i]), work)
            V[i] = V[i - 1] - (prev + 4.0 * mid + f) * (zs[i] - zs[i - 1]) / 6.0
        prev = f


@no_refcount
def _read(zs, V, z):
    """V at z, linear between nodes (and beyond the ends)."""
    n = zs.shape[0]
    dz = zs[1] - zs[0]
    k = int(np.floor((z - zs[0]) / dz))
    k = min(max(k, 0), n - 2)
    w = (z - zs[k]) / dz
    return (1.0 - w) * V[k] + w * V[k + 1]


@njit(cache=True, error_model="numpy")
def impact_ratio(ctrl, p, z_minus):
    """δ_zero = σ⁺/σ⁻ for the surface state at z⁻ moving with ż = 1."""
    x = np.empty(2 * N)
    surface(ctrl, z_minus, x[:N], x[N:])
    D = np.empty((N, N))
    mass_matrix(x[:N], p, D)
    before = 0.0
    for a in range(N):
        before += D[N - 1, a] * x[N + a]
    post = np.empty(2 * N)
    impact(x, p, post)
    mass_matrix(post[:N], p, D)
    after = 0.0
    for a in range(N):
        after += D[N - 1, a] * post[N + a]
    return after / before


@njit(cache=True, error_model="numpy")
def statistics(ctrl, p, zs, V, z_plus, z_minus, out):
    """out = (δ², V_zero(z⁻), V_zero^MAX, CR) of a step from z⁺ to z⁻."""
    base = _read(zs, V, z_plus)
    v_minus = _read(zs, V, z_minus) - base
    v_max = max(0.0, v_minus)
    lo, hi = min(z_plus, z_minus), max(z_plus, z_minus)
    for i in range(zs.shape[0]):
        if lo < zs[i] < hi:
            v_max = max(v_max, V[i] - base)
    delta = impact_ratio(ctrl, p, z_minus)
    d2 = delta * delta
    out[0], out[1], out[2] = d2, v_minus, v_max
    out[3] = v_minus * d2 / (1.0 - d2) + v_max if d2 != 1.0 else np.inf
