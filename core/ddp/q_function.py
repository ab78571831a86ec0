"""The backward pass's work at one step, on scratch the pass owns (Numba, allocation-free).

With v = (x, z) and z = (u, w), the Q-function model of Appendix A eq. (15) at step i is a
gradient q = (Q_x, Q_z) (n + nz) and a Hessian Q = [[Q_xx, Q_xz], [Q_zx, Q_zz]] in one matrix.
``kernels.backward`` calls these kernels in turn: the Gauss–Newton model, a feature's terms,
the second-order and regularisation terms, the saddle test, the policy and the value update.
Each reads and writes arrays its caller owns (the pass's arrays, indexed by the step i, or
scratch made once per pass), so none allocates and none keeps reference counts
(``core/no_refcount.py``). At the swing leg's size (n = 4, m = 2) the NumPy expressions they
replace made about thirty small arrays per step, which took most of the pass.
"""

import numpy as np

from core.linear_solve import solve
from core.no_refcount import no_refcount


@no_refcount
def gauss_newton_model(i, jacs, vxs, vxxs, xs, xref, us, ws, P, R, gs, VJ, q, Q):
    """q and Q at step i without the dynamics' second derivatives, from F_v = ``jacs[i]``
    (n, n + nz) and the next step's V_x, V_xx: q = (2P(x − x^d), 2Ru, −2G_i w) + F_vᵀ V_x and
    Q = blockdiag(2P, 2R, −2G_i) + F_vᵀ V_xx F_v. ``VJ`` (n, n + nz) is scratch."""
    J, vx, vxx, x, u, w = jacs[i], vxs[i + 1], vxxs[i + 1], xs[i], us[i], ws[i]
    n, d, m = J.shape[0], J.shape[1], u.shape[0]
    for r in range(n):
        for c in range(d):
            s = 0.0
            for t in range(n):
                s += vxx[r, t] * J[t, c]
            VJ[r, c] = s
    for a in range(d):
        g = 0.0
        for r in range(n):
            g += J[r, a] * vx[r]
        q[a] = g
        for c in range(d):
            s = 0.0
            for r in range(n):
                s += J[r, a] * VJ[r, c]
            Q[a, c] = s
    _add_weight(P, x, xref[i], 2.0, 0, q, Q)
    _add_weight(R, u, u[:0], 2.0, n, q, Q)
    _add_weight(gs[i], w, w[:0], -2.0, n + m, q, Q)


@no_refcount
def _add_weight(W, y, ref, scale, o, q, Q):
    """The gradient and Hessian of scale · (y − ref)ᵀ W (y − ref) into q and Q at offset ``o``
    (an empty ``ref`` is zero)."""
    size = y.shape[0]
    for a in range(size):
        g = 0.0
        for b in range(size):
            g += W[a, b] * (y[b] - ref[b] if ref.shape[0] else y[b])
            Q[o + a, o + b] += scale * W[a, b]
        q[o + a] += scale * g


@no_refcount
def feature_terms(feature, p, x, S, fref, f, plus, minus, jac, probe, q, Q):
    """Adds 2 J_φᵀ S (φ − φ^d) to Q_x and 2 J_φᵀ S J_φ to Q_xx (J_φ by central differences).
    ``f``, ``plus``, ``minus`` (nf,), ``jac`` (nf, n) and ``probe`` (n,) are scratch."""
    nf, n = S.shape[0], x.shape[0]
    feature(x, p, f)
    for j in range(n):
        probe[j] = x[j]
    for j in range(n):
        h = 1e-6 * max(1.0, abs(x[j]))
        probe[j] = x[j] + h
        feature(probe, p, plus)
        probe[j] = x[j] - h
        feature(probe, p, minus)
        probe[j] = x[j]
        for r in range(nf):
            jac[r, j] = (plus[r] - minus[r]) / (2.0 * h)
    for a in range(n):
        g = 0.0
        for r in range(nf):
            for t in range(nf):
                g += jac[r, a] * S[r, t] * (f[t] - fref[t])
        q[a] += 2.0 * g
        for b in range(n):
            s = 0.0
            for r in range(nf):
                for t in range(nf):
                    s += jac[r, a] * S[r, t] * jac[t, b]
            Q[a, b] += 2.0 * s


@no_refcount
def add_terms(Q, hess, second_order, n, m, mu):
    """Q += the Hessian of V_x·F (second order only) and the minimiser's regularisation, +μ
    on Q_uu's diagonal (the maximiser's comes after the saddle test: ``damp_disturbance``)."""
    d = Q.shape[0]
    if second_order:
        for a in range(d):
            for b in range(d):
                Q[a, b] += hess[a, b]
    for j in range(n, n + m):
        Q[j, j] += mu


@no_refcount
def damp_disturbance(Q, n, m, mu):
    """−μ on Q_ww's diagonal, once the saddle test has passed without it: damping shortens
    the maximiser's step, but where Q_ww is not negative definite it would turn a game with
    no saddle into one that seems to have one, and the iterations then leave the game (w
    cancelling u, the objective falling without bound)."""
    for j in range(n + m, Q.shape[0]):
        Q[j, j] -= mu


@no_refcount
def _cholesky(A, o, sign, size, low):
    """Whether sign · A[o:o+size, o:o+size] (its lower triangle) is positive definite; its
    Cholesky factor into ``low`` (size, size), which may be A itself when o = 0 and sign = 1."""
    for i in range(size):
        for j in range(i + 1):
            s = sign * A[o + i, o + j]
            for t in range(j):
                s -= low[i, t] * low[j, t]
            if i == j:
                if not s > 0.0:
                    return False
                low[i, i] = np.sqrt(s)
            else:
                low[i, j] = s / low[j, j]
    return True


@no_refcount
def is_saddle(Q, n, m, low_w, cross, schur):
    """Whether Q_zz is a saddle: Q_ww < 0 and S = Q_uu − Q_uw Q_ww⁻¹ Q_wu > 0. With
    −Q_ww = L Lᵀ, S = Q_uu + YᵀY where Y = L⁻¹ Q_wu, so two Cholesky factorisations decide it.
    ``low_w`` (k, k), ``cross`` (k, m) and ``schur`` (m, m) are scratch."""
    k, o = Q.shape[0] - n - m, n + m
    if not _cholesky(Q, o, -1.0, k, low_w):
        return False
    for c in range(m):
        for r in range(k):
            s = Q[o + r, n + c]
            for t in range(r):
                s -= low_w[r, t] * cross[t, c]
            cross[r, c] = s / low_w[r, r]
    for a in range(m):
        for b in range(a + 1):
            s = Q[n + a, n + b]
            for t in range(k):
                s += cross[t, a] * cross[t, b]
            schur[a, b] = s
    return _cholesky(schur, 0, 1.0, m, schur)


@no_refcount
def policy(i, Q, q, n, lu, rhs, sol, ks, Ks):
    """k_i = −Q_zz⁻¹ Q_z and K_i = −Q_zz⁻¹ Q_zx (eq. 4, δu and δw jointly) into ``ks[i]``,
    ``Ks[i]``, one right-hand side at a time. ``lu`` (nz, nz), ``rhs`` and ``sol`` (nz,) are
    scratch: the elimination overwrites both of its inputs."""
    nz, k, K = Q.shape[0] - n, ks[i], Ks[i]
    for c in range(-1, n):
        for a in range(nz):
            for b in range(nz):
                lu[a, b] = Q[n + a, n + b]
            rhs[a] = q[n + a] if c < 0 else Q[n + a, c]
        solve(lu, rhs, sol)
        for a in range(nz):
            if c < 0:
                k[a] = -sol[a]
            else:
                K[a, c] = -sol[a]


@no_refcount
def value_update(i, Q, q, n, ks, Ks, qk, vxs, vxxs):
    """V_x = Q_x + Kᵀ Q_zz k + Kᵀ Q_z + Q_zxᵀ k and V_xx = Q_xx + Kᵀ Q_zz K + Kᵀ Q_zx + Q_zxᵀ K,
    symmetrised (δz = k + K δx substituted into eq. 3), into ``vxs[i]``, ``vxxs[i]``; returns
    (kᵀ Q_z, ½ kᵀ Q_zz k), the expected change terms. ``qk`` (nz, 1 + n) is scratch for
    Q_zz [k K]."""
    nz, k, K, vx, vxx = Q.shape[0] - n, ks[i], Ks[i], vxs[i], vxxs[i]
    for a in range(nz):
        s = 0.0
        for b in range(nz):
            s += Q[n + a, n + b] * k[b]
        qk[a, 0] = s
        for c in range(n):
            s = 0.0
            for b in range(nz):
                s += Q[n + a, n + b] * K[b, c]
            qk[a, 1 + c] = s
    dv1, dv2 = 0.0, 0.0
    for a in range(nz):
        dv1 += k[a] * q[n + a]
        dv2 += 0.5 * k[a] * qk[a, 0]
    for r in range(n):
        s = q[r]
        for a in range(nz):
            s += K[a, r] * (qk[a, 0] + q[n + a]) + Q[n + a, r] * k[a]
        vx[r] = s
        for c in range(n):
            s = Q[r, c]
            for a in range(nz):
                s += K[a, r] * (qk[a, 1 + c] + Q[n + a, c]) + Q[n + a, r] * K[a, c]
            vxx[r, c] = s
    for r in range(n):
        for c in range(r):
            vxx[r, c] = vxx[c, r] = 0.5 * (vxx[r, c] + vxx[c, r])
    return dv1, dv2


__all__ = ["add_terms", "damp_disturbance", "feature_terms", "gauss_newton_model", "is_saddle",
           "policy", "value_update"]
