"""One PI²-WG parameter update (Anjidani et al. 2017, Table 1, with the shared cost eq. 5.3),
and the simplified PI² update that Remark 7.3 compares it with.

With R_d = (λ/σ_d²) I the projection M_{d,t,k} = R_d⁻¹ g̃ g̃ᵀ / (g̃ᵀ R_d⁻¹ g̃) = g̃ g̃ᵀ/(g̃ᵀg̃)
is the same for every joint. The exploration noise ε_k is constant along a rollout.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit


def projected_noise(gt: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """M_{t,k} ε_{d,k}: gt (K, N, L+1), eps (K, 4, L+1) → (K, N, 4, L+1)."""
    (K, N, M), D = gt.shape, eps.shape[1]
    if D != 4:
        raise ValueError(f"the noise needs 4 joints' rows (got {D})")
    out = np.empty((K, N, D, M))
    even, odd = einsum_order(M)
    _projected_noise(np.ascontiguousarray(gt, dtype=np.float64).reshape(K * N, M),
                     np.ascontiguousarray(eps, dtype=np.float64).reshape(K * D, M), N, even,
                     odd, out.reshape(K * N, D, M))
    return out


@lru_cache(maxsize=None)
def einsum_order(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The order in which NumPy's einsum adds the n products of a sum over a contiguous axis
    (its SSE2 kernel, this build's baseline): in two lanes, even and odd m, each block of eight
    from its last pair to its first, then the remaining pairs; an odd n pads the odd lane with a
    zero (−1 here). The lanes' sum is the result. Summing in this order, the learnings are
    those of the einsums ``update`` used before, to the bit: a plain loop rounds differently,
    and PI² turns last bits into other gaits."""
    even, odd = [], []
    blocks = n - n % 8
    for base in range(0, blocks, 8):
        even += [base + p for p in (6, 4, 2, 0)]
        odd += [base + p + 1 for p in (6, 4, 2, 0)]
    for m in range(blocks, n, 2):
        even.append(m)
        odd.append(m + 1 if m + 1 < n else -1)
    order = np.array(even, dtype=np.int64), np.array(odd, dtype=np.int64)
    for a in order:
        a.flags.writeable = False           # cached: shared by every call
    return order


@njit(cache=True, inline="always", error_model="numpy")
def _accumulate(lane, g, eps, e, m):
    """One coefficient's products added to a lane (g̃ᵀg̃, then g̃ᵀε_d for the four joints)."""
    n, a, b, c, d = lane
    return (n + g * g, a + g * eps[e, m], b + g * eps[e + 1, m], c + g * eps[e + 2, m],
            d + g * eps[e + 3, m])


@njit(cache=True, error_model="numpy")
def _projected_noise(gt, eps, N, even, odd, out):
    """out[r, d] = (g̃ᵀε_d / g̃ᵀg̃) g̃ for every row r = kN + n of gt (g̃ = gt[r]; a zero norm
    counts as 1), ε_d = eps[4k + d], each dot product summed in ``einsum_order``. A row's five
    dot products run at once, in scalars: one chain of additions at a time waits on each add."""
    M = out.shape[2]
    for r in range(gt.shape[0]):
        e = 4 * (r // N)                    # ε of row r's rollout
        lane0 = lane1 = (0.0, 0.0, 0.0, 0.0, 0.0)
        for t in range(even.shape[0]):
            lane0 = _accumulate(lane0, gt[r, even[t]], eps, e, even[t])
            # the padding zero: 0·ε adds a zero (ε is finite), and the lanes' sum is NumPy's
            m = odd[t]
            lane1 = _accumulate(lane1, gt[r, m] if m >= 0 else 0.0, eps, e, max(m, 0))
        norm = 0.0 + (lane0[0] + lane1[0])
        scale = norm if norm > 0 else 1.0
        for d in range(4):
            along = (0.0 + (lane0[d + 1] + lane1[d + 1])) / scale
            for m in range(M):
                out[r, d, m] = along * gt[r, m]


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
