"""One PI²-WG parameter update (Anjidani et al. 2017, Table 1, with the shared cost eq. 5.3),
and the simplified PI² update that Remark 7.3 compares it with.

With R_d = (λ/σ_d²) I the projection M_{d,t,k} = R_d⁻¹ g̃ g̃ᵀ / (g̃ᵀ R_d⁻¹ g̃) = g̃ g̃ᵀ/(g̃ᵀg̃)
is the same for every joint. The exploration noise ε_k is constant along a rollout.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def projected_noise(gt: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """M_{t,k} ε_{d,k}: gt (K, N, L+1), eps (K, 4, L+1) → (K, N, 4, L+1)."""
    norm = np.einsum("knm,knm->kn", gt, gt)
    along = np.einsum("knm,kdm->knd", gt, eps)
    out = np.empty(along.shape + gt.shape[-1:])
    _scaled_outer(along, norm, gt, out)
    return out


@njit(cache=True, error_model="numpy")
def _scaled_outer(along, norm, gt, out):
    """out[k, n, d] = along[k, n, d] / norm[k, n] · gt[k, n] (a zero norm counts as 1). The
    einsums above stay NumPy's: a loop of ours would sum in another order."""
    K, N, D = along.shape
    for k in range(K):
        for n in range(N):
            scale = norm[k, n] if norm[k, n] > 0 else 1.0
            for d in range(D):
                a = along[k, n, d] / scale
                for m in range(gt.shape[2]):
                    out[k, n, d, m] = a * gt[k, n, m]


def control_costs(theta, m_eps, sigma2, lam):
    """½ (θ_d + M ε_d)ᵀ R_d (θ_d + M ε_d) summed over d, per (k, t)."""
    v = theta[None, None] + m_eps
    return 0.5 * lam * np.einsum("kndm,d->kn", v * v, 1.0 / sigma2)


@njit(cache=True)
def libm_exp(a: np.ndarray) -> np.ndarray:
    """e^a elementwise by the C library's exp. NumPy's own vectorised exp (used where the CPU
    has AVX-512) rounds some values differently, and PI²'s learning turns such last-bit
    differences into different gaits: the same seed then learned different gaits on different
    machines."""
    out = np.empty(a.size)
    for i, v in enumerate(a.ravel()):
        out[i] = math.exp(v)
    return out.reshape(a.shape)


def probabilities(S: np.ndarray) -> np.ndarray:
    """P(τ_k) at every t from the costs-to-go S (K, N): exp(−10 (S − min)/(max − min))."""
    lo, hi = S.min(axis=0), S.max(axis=0)
    spread = np.where(hi > lo, hi - lo, 1.0)
    e = libm_exp(np.ascontiguousarray(-10.0 * (S - lo) / spread))
    return e / e.sum(axis=0)


def update(theta, eps, gt, Q, phi, sigma2, lam=0.0):
    """δΘ of Table 1.

    theta (4, L+1); eps (K, 4, L+1); gt (K, N, L+1) the g̃ of each rollout; Q (K, N) the
    immediate costs; phi (K,) the terminal costs; sigma2 (4,) the noise variances; ``lam``
    scales the control-cost term of eq. (5.3) (0 leaves it out, as Sec. 7.1 allows).
    """
    m_eps = projected_noise(gt, eps)
    q = Q + (control_costs(theta, m_eps, sigma2, lam) if lam > 0 else 0.0)
    S = np.cumsum(q[:, ::-1], axis=1)[:, ::-1] + phi[:, None]
    P = probabilities(S)
    step = np.einsum("kn,kndm->ndm", P, m_eps)
    N = Q.shape[1]
    weights = (N - np.arange(N)).astype(np.float64)
    return np.einsum("n,ndm->dm", weights, step) / weights.sum()


def simplified_update(eps, Q, phi):
    """δΘ of the simplified PI² (Remark 7.3, the paper's ref. [43]): one probability per rollout
    from its whole cost, normalised like Table 1's, and δΘ = Σ_k P(τ_k) ε_k, with no
    projection onto g̃ and no time weighting. eps (K, 4, L+1), Q (K, N), phi (K,)."""
    S = Q.sum(axis=1) + phi
    P = probabilities(S[:, None])[:, 0]
    return np.einsum("k,kdm->dm", P, eps)
