"""The HZD controller of Anjidani et al. 2017 (Sec. 3, eq. 3.2) and RABBIT in closed loop with it.

Virtual constraints y = q_b − h_d(z) with z = c q, c = (−1, 0, −½, 0, −1), and
h_d(z) = G(s) Θ, s = (z − z⁺)/(z⁻ − z⁺). Exact feedback linearisation on the controller's model
(D̂, Ĥ, friction and F_ext compensated) makes ÿ = −K_P y − K_D ẏ:

    ÿ = Y q̈ − h_d'' ż²,   Y = [I₄ 0] − h_d' c,   q̈ = D̂⁻¹(B u − Ĥ_tot)
    ⇒ (Y D̂⁻¹ B) u = −K_P y − K_D ẏ + h_d'' ż² + Y D̂⁻¹ Ĥ_tot.

Y D̂⁻¹ B is the decoupling matrix L_g L_f y. The torques are then saturated (test phase only)
and applied to the plant, whose parameters may differ from the controller's (the modelling
errors of Table A.2).

Everything the controller needs travels in one packed float64 vector ``ctrl`` (``pack``).
``closed_loop`` is the continuous-time closed loop f_cl(x) of eq. (3.3), on which the hybrid
zero dynamics are defined and checked; the walks (``walk.py``) apply the controller every δt
and hold its torques, as Appendix A does.
"""

import numpy as np
from numba import njit

from core.models.rabbit.bezier import basis
from core.models.rabbit.dynamics import (DYN_WORK, N, T_D, T_F, T_H, T_QDD, T_TRIG,
                                         _accelerations, terms)
from core.no_refcount import no_refcount
from core.models.rabbit.linalg import cholesky, cholesky_solve
from core.models.rabbit.params import SIZE as PARAMS

C = np.array([-1.0, 0.0, -0.5, 0.0, -1.0])
NB = N - 1                                  # actuated joints
KP, KD, UMAX, ZP, ZM, DEGREE, SAME_MODEL = range(7)
MODEL = 7                                   # the controller's parameter vector p̂
THETA = MODEL + PARAMS                      # Θ, row-major (4, L+1)
SINGULAR = 1e-8                             # scaled |det| below which the decoupling matrix is singular
MAX_DEGREE = 20
# scratch of ``control`` and ``evaluate`` (flat, like the dynamics' own): h_d and its two
# derivatives, the Bezier basis ``desired`` computes them from, a Cholesky factor, u and q̈,
# then the dynamics' scratch, where ``terms`` leaves D̂, Ĥ (Ĥ_tot once ``control`` has taken F̂
# off) and F̂
_HD = 0
_BASIS = _HD + 3 * NB                       # where ``desired`` puts the basis
_CHOL = _BASIS + 3 * (MAX_DEGREE + 1)
_U = _CHOL + 25
_QDD = _U + NB
_DYN = _QDD + N
WORK = _DYN + DYN_WORK
_D, _HTOT, _F = _DYN + T_D, _DYN + T_H, _DYN + T_F


def pack(theta, z_plus, z_minus, model, same_model, kp=500.0, kd=50.0, torque_limit=np.inf):
    """The ``ctrl`` vector: gains, limit, z⁺/z⁻, Bezier degree, the controller's model, Θ."""
    theta = np.asarray(theta, dtype=np.float64)
    if np.shape(model) != (PARAMS,):
        raise ValueError(f"the controller's model must be a params() vector of {PARAMS} numbers "
                         f"(got shape {np.shape(model)})")
    if not 1 <= theta.shape[1] - 1 <= MAX_DEGREE:
        raise ValueError(f"the Bezier degree must lie in [1, {MAX_DEGREE}] (got {theta.shape[1] - 1})")
    head = [kp, kd, torque_limit, z_plus, z_minus, theta.shape[1] - 1, 1.0 if same_model else 0.0]
    return np.concatenate([np.asarray(head, dtype=np.float64), model, theta.ravel()])


@no_refcount
def phase(x, ctrl):
    """(z, ż, s)."""
    z, zd = 0.0, 0.0
    for a in range(N):
        z += C[a] * x[a]
        zd += C[a] * x[N + a]
    return z, zd, (z - ctrl[ZP]) / (ctrl[ZM] - ctrl[ZP])


@no_refcount
def desired(ctrl, s, w, o):
    """h_d and its first two derivatives in z at phase s into w[o:], w[o + NB:] and
    w[o + 2 NB:]; w[o + 3 NB:] takes 3(L+1) scratch numbers."""
    L = int(ctrl[DEGREE])
    g = o + 3 * NB
    dg, ddg = g + L + 1, g + 2 * (L + 1)
    basis(L, s, w, g)
    span = ctrl[ZM] - ctrl[ZP]
    for d in range(NB):
        a, b, c = 0.0, 0.0, 0.0
        for m in range(L + 1):
            th = ctrl[THETA + d * (L + 1) + m]
            a += w[g + m] * th
            b += w[dg + m] * th
            c += w[ddg + m] * th
        w[o + d], w[o + NB + d], w[o + 2 * NB + d] = a, b / span, c / (span * span)


@no_refcount
def _linearised(x, ctrl, w, zd, qdd):
    """q̈ of [Y; D̂₅] q̈ = [v + h_d'' ż²; −Ĥ_tot,5] with v = −K_P y − K_D ẏ (D̂, Ĥ_tot and h_d
    with its derivatives in ``control``'s scratch w); returns that matrix's |det| over the
    product of its rows' lengths (Hadamard: at most 1).

    Row d < 4 of Y is e_dᵀ − h1_d c, so q̈_d = r_d + h1_d ζ with ζ = c q̈; with the last row
    this leaves two equations in ζ and q̈₅, and det[Y; D̂₅] = α D̂₅₅ + c₅ γ with
    α = 1 − Σ_{d<4} c_d h1_d and γ = Σ_{d<4} D̂₅d h1_d.
    """
    last_row = _D + N * NB               # D̂₅
    alpha, beta, gamma, rhs = 1.0, 0.0, 0.0, -w[_HTOT + NB]
    rows = 1.0
    for d in range(NB):
        h, h1, h2 = w[_HD + d], w[_HD + NB + d], w[_HD + 2 * NB + d]
        r = (-ctrl[KP] * (x[d] - h) - ctrl[KD] * (x[N + d] - h1 * zd) + h2 * zd * zd)
        qdd[d] = r
        alpha -= C[d] * h1
        beta += C[d] * r
        gamma += w[last_row + d] * h1
        rhs -= w[last_row + d] * r
        norm2 = 0.0
        for a in range(N):
            e = (1.0 if a == d else 0.0) - h1 * C[a]
            norm2 += e * e
        rows *= np.sqrt(norm2)
    last = 0.0
    for a in range(N):
        last += w[last_row + a] * w[last_row + a]
    rows *= np.sqrt(last)
    d55 = w[last_row + NB]
    det = alpha * d55 + C[NB] * gamma
    if det == 0.0:
        return 0.0
    # α ζ − c₅ q̈₅ = β and γ ζ + D̂₅₅ q̈₅ = rhs
    zeta = (beta * d55 + C[NB] * rhs) / det
    qdd[NB] = (alpha * rhs - gamma * beta) / det
    for d in range(NB):
        qdd[d] += w[_HD + NB + d] * zeta
    return abs(det) / rows


@no_refcount
def control(x, ctrl, u, qdd_model, work):
    """The torques u (saturated at ``ctrl[UMAX]``) and the q̈ the controller's model predicts
    for them. Returns the scaled |det| of [Y; D̂₅], which vanishes with the decoupling matrix
    (det(Y D̂⁻¹ B) = det[Y; D̂₅] / det D̂); below ``SINGULAR`` u is not usable. ``work``:
    WORK scratch numbers.

    Unsaturated, the q̈ of exact linearisation solves the four output equations
    Y q̈ = −K_P y − K_D ẏ + h_d'' ż² with the unactuated row D̂₅ q̈ = −Ĥ_tot,5 (``_linearised``);
    then u = (D̂ q̈ + Ĥ_tot)₁..₄. Saturated torques need q̈ = D̂⁻¹(B u − Ĥ_tot) again.
    """
    terms(x, ctrl[MODEL:MODEL + PARAMS], work, _DYN)
    for a in range(N):
        work[_HTOT + a] -= work[_F + a]        # friction and J_topᵀF_ext, compensated
    z, zd, s = phase(x, ctrl)
    desired(ctrl, s, work, _HD)
    det = _linearised(x, ctrl, work, zd, qdd_model)
    limit = ctrl[UMAX]
    clipped = False
    for d in range(NB):
        t = work[_HTOT + d]
        for a in range(N):
            t += work[_D + N * d + a] * qdd_model[a]
        if t > limit or t < -limit:
            t = limit if t > 0.0 else -limit
            clipped = True
        u[d] = t
    if clipped:
        cholesky(work, _D, _CHOL, N)
        for a in range(N):
            qdd_model[a] = (u[a] if a < NB else 0.0) - work[_HTOT + a]
        cholesky_solve(work, _CHOL, N, qdd_model, 0)
    return det


@no_refcount
def evaluate(x, ctrl, p, u, qdd, work):
    """u, and the plant's q̈ under it; returns the decoupling |det| like ``control``."""
    det = control(x, ctrl, u, qdd, work)
    if ctrl[SAME_MODEL] == 0.0:
        _accelerations(x, u, p, work, _DYN)
        for a in range(N):
            qdd[a] = work[_DYN + T_QDD + a]
    return det


# where sin θ, cos θ, θ̇ of the state that ``control`` or ``evaluate`` last saw lie in their
# ``work`` (``terms`` leaves them in its scratch; θ does not depend on the model)
LAST_TRIG = _DYN + T_TRIG


@njit(cache=True, error_model="numpy")
def closed_loop(x, context, p, dx):
    """ẋ of the plant in closed loop (the ``dynamics`` the shared RK4 integrates);
    ``context`` = (ctrl, WORK scratch numbers)."""
    ctrl, work = context
    u, qdd = work[_U:_U + NB], work[_QDD:_QDD + N]
    evaluate(x, ctrl, p, u, qdd, work)
    for i in range(N):
        dx[i] = x[N + i]
        dx[N + i] = qdd[i]


@njit(cache=True, error_model="numpy")
def transition(states, n, ctrl, out):
    """g̃(z, ż) of eq. (4.2) at the first ``n`` states (rows of ``out``, L+1 each), the rows
    after them a copy of the last one computed."""
    L = int(ctrl[DEGREE])
    span = ctrl[ZM] - ctrl[ZP]
    g = np.empty(3 * (L + 1))           # the basis and its two derivatives
    dg, ddg = L + 1, 2 * (L + 1)
    for j in range(out.shape[0]):
        if j >= max(n, 1):
            out[j] = out[j - 1]
            continue
        z, zd, s = phase(states[j], ctrl)
        basis(L, s, g, 0)
        r = zd / span
        for m in range(L + 1):
            out[j, m] = ctrl[KP] * g[m] + ctrl[KD] * r * g[dg + m] + r * r * g[ddg + m]


@njit(cache=True, error_model="numpy")
def transitions(states, done, ctrls, out):
    """``transition`` of K walks: states (K, ≥n+1, 10), ``done[k, 0]`` samples walked, ctrls
    (K, ·), out (K, n, L+1)."""
    for k in range(ctrls.shape[0]):
        transition(states[k], done[k, 0], ctrls[k], out[k])
