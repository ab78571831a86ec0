"""DDP and minimax DDP sweeps (Numba): linearisation, backward pass, forward pass.

Running cost (Morimoto et al. eq. 9, 10, 13) and terminal cost (eq. 14):

    r(x, u, w, i) = (x − x^d_i)ᵀ P (x − x^d_i) + uᵀ R u − wᵀ G w + (φ(x) − φ^d)ᵀ S (φ(x) − φ^d)

(G = 0 with no disturbance inputs is standard DDP, and G may differ per step, G_i; φ a model
feature such as the centre of mass velocity of eq. 9, ``feature(x, p, out)``, with Gauss–Newton
second derivatives). The terminal cost is the caller's: the backward pass starts from its
V_x(N), V_xx(N). With z = (u, w), the backward pass builds
the Q-function model of Appendix A eq. (15), with the second-order terms V_x(i+1)·F_vv or
without them (Gauss–Newton / iLQR), and solves the minimising δu and the maximising δw of eq.
(4) jointly: δz = k + K δx, k = −Q_zz⁻¹ Q_z, K = −Q_zz⁻¹ Q_zx. The value model then follows
from substituting δz back into eq. (3):

    V_x  = Q_x + Kᵀ Q_zz k + Kᵀ Q_z + Q_xz k
    V_xx = Q_xx + Kᵀ Q_zz K + Kᵀ Q_zx + Q_xz K

which is eq. (5) where Q_uw = 0 and exact otherwise. Regularisation adds μ to the diagonal of
Q_uu and subtracts it from that of Q_ww; a pass fails (returns False) when Q_ww is not negative
definite or the Schur complement Q_uu − Q_uw Q_ww⁻¹ Q_wu is not positive definite. The
per-step work is ``q_function``'s, on scratch made once per pass.

Where a step's game has no saddle because Q_ww is not negative definite, the backward pass can
instead raise that step's disturbance weight (``raise_floor`` > 0): wherever Q_ww is not at most
−raise_floor·I, G_i += ν_i I with the least ν_i that makes it so (a barely concave maximiser
would make the gains ill-conditioned). The raised G_i is part of the objective from then on,
so the design is the exact minimax solution of the game with those weights.
"""

import numpy as np
from numba import njit, prange, types

from core.ddp.derivatives import (JACOBIAN_SIGNATURE, VECTOR, JacobianType, StepType,
                                  contracted_hessian, jacobian, jacobian_hessian)
from core.ddp.q_function import (add_terms, damp_disturbance, feature_terms, gauss_newton_model,
                                 is_saddle, policy, value_update)
from core.no_refcount import no_refcount

# The sweeps take the model's step and feature as first-class functions of fixed signatures,
# so each compiles once and Numba's disk cache serves every model and process (a dispatcher
# argument is typed by its object, so it missed the cache in every new process).
FEATURE_SIGNATURE = types.void(VECTOR, VECTOR, VECTOR)
FeatureType = types.FunctionType(FEATURE_SIGNATURE)
_MATRIX = types.float64[:, ::1]
_STACK = types.float64[:, :, ::1]


@njit(cache=True, error_model="numpy")
def _stack(x, u, w):
    n, m = x.shape[0], u.shape[0]
    v = np.empty(n + m + w.shape[0])
    v[:n], v[n:n + m], v[n + m:] = x, u, w
    return v


@njit(JACOBIAN_SIGNATURE, cache=True, error_model="numpy")
def no_jacobian(x, u, w, p, dt, out):
    """The analytic Jacobian of models without one (``linearize`` then differences the step)."""


@njit(types.void(StepType, JacobianType, types.boolean, VECTOR, types.float64, _MATRIX, _MATRIX,
                 _MATRIX, _STACK, _STACK), parallel=True, cache=True, error_model="numpy")
def linearize(step, analytic_jacobian, analytic, p, dt, xs, us, ws, correction, jacs):
    """F_v (n, n + m + k) at every step of the nominal trajectory, in parallel: the model's
    ``analytic_jacobian`` where ``analytic``, else central differences of ``step``; with the
    affine model correction's A_i, B_i added where there is one."""
    n, m = xs.shape[1], us.shape[1]
    for i in prange(us.shape[0]):
        if analytic:
            analytic_jacobian(xs[i], us[i], ws[i], p, dt, jacs[i])
        else:
            v = _stack(xs[i], us[i], ws[i])
            probe, plus, minus = np.empty(v.shape[0]), np.empty(n), np.empty(n)
            jacobian(step, v, n, m, p, dt, jacs[i], probe, plus, minus)
        if correction.shape[0]:
            jacs[i][:, :n + m] += correction[i][:, :n + m]


@njit(types.void(StepType, _STACK, types.int64, VECTOR, VECTOR, VECTOR, VECTOR, types.float64,
                 VECTOR), cache=True, error_model="numpy")
def advance(step, correction, i, x, u, w, p, dt, out):
    """x_{i+1} = F(x_i, u_i, w_i) + ΔF̂_i(x_i, u_i) (eq. 11), ΔF̂_i = C_i (x, u, 1) when the
    problem carries a learned correction C (N, n, n + m + 1), none when C is empty."""
    step(x, u, w, p, dt, out)
    if correction.shape[0]:
        n, m = x.shape[0], u.shape[0]
        c = correction[i]
        for r in range(n):
            total = c[r, n + m]
            for j in range(n):
                total += c[r, j] * x[j]
            for j in range(m):
                total += c[r, n + j] * u[j]
            out[r] += total


@njit(FEATURE_SIGNATURE, cache=True, error_model="numpy")
def no_feature(x, p, out):
    """The feature of problems without one (S is 0×0)."""


@no_refcount
def _quadratic(W, y, ref):
    """(y − ref)ᵀ W (y − ref); an empty ``ref`` is zero."""
    total = 0.0
    for a in range(y.shape[0]):
        row = 0.0
        for b in range(y.shape[0]):
            row += W[a, b] * (y[b] - ref[b] if ref.shape[0] else y[b])
        total += (y[a] - ref[a] if ref.shape[0] else y[a]) * row
    return total


@njit(cache=True, error_model="numpy")
def _raise(qww, floor):
    """The least ν with Q_ww − 2ν I ≤ −floor·I (ν ≥ 0)."""
    return max(0.0, 0.5 * (np.linalg.eigvalsh(qww)[-1] + floor))


@njit(types.Tuple((types.boolean, types.float64, types.float64))(
    StepType, FeatureType, JacobianType, types.boolean, VECTOR, types.float64, _MATRIX, _MATRIX,
    _MATRIX, _STACK, _MATRIX, _MATRIX, _MATRIX, _STACK, _MATRIX, VECTOR, VECTOR, _MATRIX,
    types.float64, types.boolean, types.float64, _MATRIX, _STACK, _MATRIX, _STACK), cache=True,
    error_model="numpy")
def backward(step, feature, analytic_jacobian, analytic, p, dt, xs, us, ws, jacs, xref, P, R, gs,
             S, fref, vx_n, vxx_n, mu, second_order, raise_floor, k_out, gain_out, vx_out,
             vxx_out):
    """One backward pass; returns (ok, ΔV1 = Σ kᵀQ_z, ΔV2 = Σ ½kᵀQ_zz k), the expected change
    terms, or (False, the step where Q_zz is no saddle, 0). The second-order term V_x·F_vv
    comes from differences of the model's analytic Jacobian where ``analytic``, else from
    second differences of ``step``.

    ``gs`` (N, k, k) holds G_i, raised in place where ``raise_floor`` > 0 (see the module's
    doc). Writes the feedforward k (N, m + k), gains K (N, m + k, n) and V_x, V_xx (N + 1, ...)."""
    steps, n, m, kw = us.shape[0], xs.shape[1], us.shape[1], ws.shape[1]
    nz = m + kw
    vx_out[steps], vxx_out[steps] = vx_n, vxx_n
    hess, out = np.zeros((n + nz, n + nz)), np.empty(n)
    q, Q, VJ = np.empty(n + nz), np.empty((n + nz, n + nz)), np.empty((n, n + nz))
    low_w, cross, schur = np.empty((kw, kw)), np.empty((kw, m)), np.empty((m, m))
    lu, rhs, sol, qk = np.empty((nz, nz)), np.empty(nz), np.empty(nz), np.empty((nz, 1 + n))
    nf = S.shape[0]
    f, plus, minus, jac_f, probe = (np.empty(nf), np.empty(nf), np.empty(nf), np.empty((nf, n)),
                                    np.empty(n))
    dv1, dv2 = 0.0, 0.0
    for i in range(steps - 1, -1, -1):
        if second_order and analytic:
            jacobian_hessian(analytic_jacobian, _stack(xs[i], us[i], ws[i]), n, m, p, dt,
                             vx_out[i + 1], hess)
        elif second_order:
            contracted_hessian(step, _stack(xs[i], us[i], ws[i]), n, m, p, dt, vx_out[i + 1],
                               hess, out)
        gauss_newton_model(i, jacs, vx_out, vxx_out, xs, xref, us, ws, P, R, gs, VJ, q, Q)
        if nf:
            feature_terms(feature, p, xs[i], S, fref, f, plus, minus, jac_f, probe, q, Q)
        add_terms(Q, hess, second_order, n, m, mu)
        nu = _raise(Q[n + m:, n + m:].copy(), raise_floor) if raise_floor > 0.0 and kw > 0 else 0.0
        if nu > 0.0:
            for j in range(kw):
                gs[i, j, j] += nu
                Q[n + m + j, n + m + j] -= 2.0 * nu
                q[n + m + j] -= 2.0 * nu * ws[i, j]
        if not is_saddle(Q, n, m, low_w, cross, schur):
            return False, float(i), 0.0
        damp_disturbance(Q, n, m, mu)
        policy(i, Q, q, n, lu, rhs, sol, k_out, gain_out)
        d1, d2 = value_update(i, Q, q, n, k_out, gain_out, qk, vx_out, vxx_out)
        dv1 += d1
        dv2 += d2
    return True, dv1, dv2


@no_refcount
def _controls_and_cost(i, alpha, k, gains, xs, us, ws, xref, P, R, gs, new_x, new_u, new_w):
    """Step i of the forward pass: (u, w) = (ū, w̄) + α k + K (x − x̄) into ``new_u[i]``,
    ``new_w[i]``, and the running cost without its feature term."""
    x, u, w, m = new_x[i], new_u[i], new_w[i], us.shape[1]
    for a in range(k.shape[1]):
        dz = alpha * k[i, a]
        for c in range(x.shape[0]):
            dz += gains[i, a, c] * (x[c] - xs[i, c])
        if a < m:
            u[a] = us[i, a] + dz
        else:
            w[a - m] = ws[i, a - m] + dz
    return _quadratic(P, x, xref[i]) + _quadratic(R, u, u[:0]) - _quadratic(gs[i], w, w[:0])


@njit(types.float64(StepType, FeatureType, VECTOR, types.float64, _STACK, VECTOR, _MATRIX,
                    _MATRIX, _MATRIX, _MATRIX, _STACK, types.float64, _MATRIX, _MATRIX, _MATRIX,
                    _STACK, _MATRIX, VECTOR, _MATRIX, _MATRIX, _MATRIX),
      cache=True, error_model="numpy")
def forward(step, feature, p, dt, correction, x0, xs, us, ws, k, gains, alpha, xref, P, R, gs,
            S, fref, new_x, new_u, new_w):
    """Roll the model out from ``x0`` under z = z̄ + α k + K (x − x̄); returns the running
    cost (inf if it diverges)."""
    steps = us.shape[0]
    new_x[0] = x0
    cost, f = 0.0, np.empty(S.shape[0])
    for i in range(steps):
        cost += _controls_and_cost(i, alpha, k, gains, xs, us, ws, xref, P, R, gs, new_x, new_u,
                                   new_w)
        if S.shape[0]:
            feature(new_x[i], p, f)
            cost += _quadratic(S, f, fref)
        advance(step, correction, i, new_x[i], new_u[i], new_w[i], p, dt, new_x[i + 1])
        if not np.all(np.isfinite(new_x[i + 1])):
            return np.inf
    return cost


__all__ = ["advance", "backward", "forward", "linearize", "no_feature", "no_jacobian"]
