"""The trajectory cost of PI²-WG (Anjidani et al. 2017, Sec. 7.1) from a walk's records.

Per sample j: Q_j = r_stance + r_impact + r_knee + r_torque + 2|z̈|, with the impact terms on
the samples whose interval holds a strike (and there also r_stance and r_torque of the instant
just after the strike, which the finer resolution at impact sees and the 0.01 s grid does not); after a failure every remaining Q_j is the fill
1.5e6, which also caps every Q_j. The terminal cost is φ = A (speed_lastStep − v_des)².
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.models.rabbit import walk as W

EPS = 1e-10
MU_CAP = 200.0
FILL = 1.5e6


@dataclass(frozen=True)
class CostWeights:
    v_des: float
    mu_des: float = 0.5
    peak_torque: float = 60.0
    stance: float = 1500.0
    strike: float = 15000.0
    lift_off: float = 1.5e6
    stability: float = 100.0
    knee: float = 1e5
    torque: float = 100.0
    z_ddot: float = 2.0
    slow: float = 5e6          # A when the last step is slower than v_des
    fast: float = 5e4          # A otherwise


def friction_ratio(tangential, normal):
    """μ = |F_T|/(F_N + ε), capped at 200; a foot the ground pulls (F_N ≤ 0) needs the cap."""
    with np.errstate(over="ignore"):          # a failing walk's forces: μ = inf, then the cap
        mu = np.abs(tangential) / (np.maximum(normal, 0.0) + EPS)
    return np.where(normal > 0.0, np.minimum(mu, MU_CAP), MU_CAP)


def impact_terms(impacts: np.ndarray, w: CostWeights) -> np.ndarray:
    """r_impact of each strike: impacts (..., M, IMPACT_SIZE), the strikes of a walk in order."""
    mu2 = friction_ratio(impacts[..., W.I_FT], impacts[..., W.I_FN])
    vn = impacts[..., W.I_VN]
    r = w.strike * np.maximum(mu2 - w.mu_des, 0.0)
    r += np.where(vn <= 0.0, w.lift_off * np.abs(vn - 0.01), 0.0)
    cr, d2 = impacts[..., W.I_CR], impacts[..., W.I_DELTA2]
    r += w.stability * np.where(cr > 0.0, cr, 0.0)
    r += w.stability * np.where(d2 > 1.0, d2, 0.0)
    v_minus = impacts[..., W.I_V_MINUS]
    r[..., 1:] += w.stability * np.abs(np.diff(v_minus, axis=-1))   # r³_FixedPoint, 2nd strike on
    # the finer resolution at impact: r_stance and r_torque of the instant after the strike too
    mu1 = friction_ratio(impacts[..., W.I_POST_FT], impacts[..., W.I_POST_FN])
    r += w.stance * np.maximum(mu1 - w.mu_des, 0.0)
    u = impacts[..., W.I_POST_U:W.I_POST_U + 4]
    r += w.torque * np.maximum(np.abs(u) - w.peak_torque, 0.0).sum(axis=-1)
    return np.where(np.isfinite(r), r, FILL)


def running_costs(states, samples, impacts, done, n_impacts, w: CostWeights, steps: int):
    """Q (K, steps) of K walks: states (K, ≥steps+1, 10), samples (K, ≥steps, 8), impacts
    (K, M, IMPACT_SIZE), done and n_impacts (K,) as the walks returned them."""
    done, n_impacts = np.asarray(done), np.asarray(n_impacts)
    s, x = samples[:, :steps], states[:, :steps]
    mu1 = friction_ratio(s[..., W.S_FT], s[..., W.S_FN])
    Q = w.stance * np.maximum(mu1 - w.mu_des, 0.0)
    Q += w.knee * (np.maximum(-x[..., 2], 0.0) + np.maximum(-x[..., 3], 0.0))
    Q += w.torque * np.maximum(np.abs(s[..., W.S_U:W.S_U + 4]) - w.peak_torque, 0.0).sum(axis=-1)
    Q += w.z_ddot * np.abs(s[..., W.S_ZDD])
    struck = np.arange(impacts.shape[1])[None, :] < n_impacts[:, None]
    if struck.any():
        k, m = np.nonzero(struck)
        at = np.minimum(impacts[k, m, W.I_SAMPLE].astype(int), steps - 1)
        np.add.at(Q, (k, at), impact_terms(impacts, w)[k, m])
    Q[np.arange(steps)[None, :] >= done[:, None]] = FILL
    # no sample costs more than a failed one (a near-singular decoupling matrix can ask for
    # torques of 1e40 N·m)
    return np.where(np.isfinite(Q), np.minimum(Q, FILL), FILL)


def last_step_speed(impacts: np.ndarray, n_impacts: int) -> float:
    """|p₂| / (t_lastImpact − t_lastButOneImpact); the first step counts from t = 0."""
    if n_impacts == 0:
        return 0.0
    last = impacts[n_impacts - 1]
    before = impacts[n_impacts - 2, W.I_TIME] if n_impacts >= 2 else 0.0
    return float(last[W.I_LENGTH] / max(last[W.I_TIME] - before, EPS))


def terminal_cost(impacts, n_impacts, w: CostWeights) -> float:
    v = last_step_speed(impacts, n_impacts)
    a = w.slow if v < w.v_des else w.fast
    return a * (v - w.v_des) ** 2
