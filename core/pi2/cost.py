"""The trajectory cost of PI²-WG (Anjidani et al. 2017, Sec. 7.1) from a walk's records.

Per sample j: Q_j = r_stance + r_impact + r_knee + r_torque + 2|z̈|, with the impact terms on
the samples whose interval holds a strike (and there also r_stance and r_torque of the instant
just after the strike, which the finer resolution at impact sees and the 0.01 s grid does not); after a failure every remaining Q_j is the fill
1.5e6, which also caps every Q_j. The terminal cost is φ = A (speed_lastStep − v_des)².

The per-sample and per-strike terms are Numba kernels: on a learning's (10, 300) arrays NumPy
spent most of its time between operations (0.88 s of a 15 s learning of 1500 updates). They add
the terms in the order the NumPy expressions did, so the costs, and the learnings, are the same
to the bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, vectorize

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


@vectorize(["float64(float64, float64)"], cache=True)
def _ratio(tangential, normal):
    if not normal > 0.0:
        return MU_CAP
    mu = abs(tangential) / (normal + EPS)
    return MU_CAP if mu > MU_CAP else mu


def friction_ratio(tangential, normal):
    """μ = |F_T|/(F_N + ε), capped at 200; a foot the ground pulls (F_N ≤ 0) needs the cap.
    Elementwise on arrays; a NaN force stays NaN, and a cost with it becomes the fill."""
    with np.errstate(invalid="ignore"):      # comparing a NaN sets the FPU's invalid flag
        return _ratio(tangential, normal)


@njit(cache=True, error_model="numpy")
def _excess(v):
    """max(v, 0) with NumPy's rule for NaN: it stays NaN."""
    return v if (v >= 0.0 or v != v) else 0.0


@njit(cache=True, error_model="numpy")
def _torque_excess(u, peak):
    """Σ_d max(|u_d| − peak, 0) over the four joints, summed in order."""
    s = 0.0
    for d in range(4):
        s += _excess(abs(u[d]) - peak)
    return s


# the kernels' weight vector (``_weights``)
MU_DES, PEAK, STANCE, STRIKE, LIFT_OFF, STABILITY, KNEE, TORQUE, Z_DDOT = range(9)


def _weights(w: CostWeights) -> np.ndarray:
    return np.array([w.mu_des, w.peak_torque, w.stance, w.strike, w.lift_off, w.stability,
                     w.knee, w.torque, w.z_ddot])


@njit(cache=True, error_model="numpy")
def _impact_term(impacts, m, w):
    """r_impact of strike m of a walk's records ``impacts`` (M, IMPACT_SIZE), plus r_stance
    and r_torque of the instant just after it."""
    row = impacts[m]
    r = w[STRIKE] * _excess(_ratio(row[W.I_FT], row[W.I_FN]) - w[MU_DES])
    vn = row[W.I_VN]
    r += w[LIFT_OFF] * abs(vn - 0.01) if vn <= 0.0 else 0.0
    cr, d2 = row[W.I_CR], row[W.I_DELTA2]
    r += w[STABILITY] * (cr if cr > 0.0 else 0.0)
    r += w[STABILITY] * (d2 if d2 > 1.0 else 0.0)
    if m > 0:                                                  # r³_FixedPoint, 2nd strike on
        r += w[STABILITY] * abs(row[W.I_V_MINUS] - impacts[m - 1, W.I_V_MINUS])
    # the finer resolution at impact: r_stance and r_torque of the instant after the strike too
    r += w[STANCE] * _excess(_ratio(row[W.I_POST_FT], row[W.I_POST_FN]) - w[MU_DES])
    r += w[TORQUE] * _torque_excess(row[W.I_POST_U:W.I_POST_U + 4], w[PEAK])
    return r if np.isfinite(r) else FILL


@njit(cache=True, error_model="numpy")
def _impact_terms(impacts, w, out):
    for k in range(impacts.shape[0]):
        for m in range(impacts.shape[1]):
            out[k, m] = _impact_term(impacts[k], m, w)


def impact_terms(impacts: np.ndarray, w: CostWeights) -> np.ndarray:
    """r_impact of each strike: impacts (..., M, IMPACT_SIZE), the strikes of a walk in order."""
    flat = np.ascontiguousarray(impacts, dtype=np.float64).reshape(-1, *impacts.shape[-2:])
    out = np.empty(flat.shape[:2])
    _impact_terms(flat, _weights(w), out)
    return out.reshape(impacts.shape[:-1])


@njit(cache=True, error_model="numpy")
def _sample_cost(x, s, w):
    """r_stance + r_knee + r_torque + 2|z̈| of one sample: state x, record s."""
    q = w[STANCE] * _excess(_ratio(s[W.S_FT], s[W.S_FN]) - w[MU_DES])
    q += w[KNEE] * (_excess(-x[2]) + _excess(-x[3]))
    q += w[TORQUE] * _torque_excess(s[W.S_U:W.S_U + 4], w[PEAK])
    q += w[Z_DDOT] * abs(s[W.S_ZDD])
    return q


@njit(cache=True, error_model="numpy")
def _running_costs(states, samples, impacts, done, n_impacts, w, Q):
    steps = Q.shape[1]
    for k in range(Q.shape[0]):
        for j in range(steps):
            Q[k, j] = _sample_cost(states[k, j], samples[k, j], w)
        for m in range(min(n_impacts[k], impacts.shape[1])):
            Q[k, min(int(impacts[k, m, W.I_SAMPLE]), steps - 1)] += _impact_term(impacts[k], m, w)
        for j in range(steps):
            q = Q[k, j]
            # no sample costs more than a failed one (a near-singular decoupling matrix can
            # ask for torques of 1e40 N·m)
            Q[k, j] = FILL if (j >= done[k] or not np.isfinite(q)) else min(q, FILL)


def running_costs(states, samples, impacts, done, n_impacts, w: CostWeights, steps: int):
    """Q (K, steps) of K walks: states (K, ≥steps+1, 10), samples (K, ≥steps, 8), impacts
    (K, M, IMPACT_SIZE), done and n_impacts (K,) as the walks returned them."""
    Q = np.empty((len(states), steps))
    _running_costs(states, samples, impacts, np.asarray(done, dtype=np.int64),
                   np.asarray(n_impacts, dtype=np.int64), _weights(w), Q)
    return Q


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
