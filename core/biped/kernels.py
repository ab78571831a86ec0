"""The biped DP's sweeps (Numba, parallel over the nodes of all three phases).

Improvement sweep (thesis Algorithm 1), per node s of phase q, with the values only going
down (V starts at the fail value, so every stored value is an upper bound):

    normal:    ``samples`` random stiffnesses per stance leg, swing leg held up, simulate Δt,
               c = cost(Δt) + e^(−μ Δt) V_q'(s')                     (lines 7–15)
    placement: (flight, single) random t ∈ (0, Δt) under the held stiffnesses, then the
               swing foot lands where the leg just reaches the ground at rest length,
               c = cost(t) + e^(−μ t) V_q+1(s'), kept only if it gains switch_threshold
                                                                      (lines 17–25)

The arrival (phase, grid position, cost, decay) of each node's best candidate is cached, so
the evaluation sweep (Sec. 3.4.4, interleaved policy evaluation) only interpolates.
Arrivals outside their phase's grid, and falls, are worth the fail value (eq. 3.8).
"""

import numpy as np
from numba import njit, prange

from core.dp.kernels import uniform
from core.interpolation import interpolate, locate, state_at
from core.models.smm import costs
from core.models.smm.dynamics import DOUBLE, FALLEN, FLIGHT, LEG, MAX_EVENTS, touch_down
from core.models.smm.encoding import decode, encode
from core.models.smm.simulation import advance

NO_ARRIVAL = -1
SNAP = 1e-9
_NO_PERIODIC = np.zeros(5, dtype=np.int64)
PHASE_DIMS = np.array([3, 4, 5], dtype=np.int64)  # axes per table: flight, single, double


@njit(cache=True, error_model="numpy")
def phase_of(g, offsets):
    q = 0
    while g >= offsets[q + 1]:
        q += 1
    return q


@njit(cache=True, error_model="numpy")
def _arrive(q, cur, c, lowers, spacings, ns, e, pos):
    """Encode the simulated state into phase ``q``'s grid; False when off the grid."""
    d = q + 3
    encode(q, cur, c[1:3], e[:d])
    inside = True
    for i in range(d):  # a coordinate the dynamics keep fixed (a step length) may round past its bound
        upper = lowers[q, i] + spacings[q, i] * (ns[q, i] - 1)
        if not lowers[q, i] - SNAP <= e[i] <= upper + SNAP:
            inside = False
    locate(e[:d], lowers[q, :d], spacings[q, :d], ns[q, :d], _NO_PERIODIC[:d], 1, pos[:d])
    return inside


@njit(cache=True, error_model="numpy")
def value_at(value, q, pos, ns, strides, offsets, dims, frac, offs):
    d = dims[q]
    return interpolate(value[offsets[q]:offsets[q + 1]], pos[:d], ns[q, :d], _NO_PERIODIC[:d],
                       strides[q, :d], frac[:d], offs[:d])


@njit(cache=True, error_model="numpy")
def biased_draw(r, k_lo, k_hi):
    """Stiffness for uniform ``r``: either bound with probability 1/4 each, else uniform.

    Leg force is affine in k, so minimum-time controls are mostly bang-bang. On a 1.16 M-state
    grid (running target) the basin after 20 rounds held 950,815 states with these draws
    against 811,653 with uniform ones, and the mean value was 0.834 against 0.909.
    """
    if r < 0.25:
        return k_lo
    if r >= 0.75:
        return k_hi
    return k_lo + (2.0 * r - 0.5) * (k_hi - k_lo)


@njit(cache=True, error_model="numpy")
def _self_weight(g, q, pos, ns, strides, offsets, dims):
    """Interpolation weight of node ``g`` itself at arrival ``pos`` of the same table."""
    if q != phase_of(g, offsets):
        return 0.0
    local = g - offsets[q]
    weight = 1.0
    for i in range(dims[q]):
        gap = abs(pos[i] - (local // strides[q, i]) % ns[q, i])
        if gap >= 1.0:
            return 0.0
        weight *= 1.0 - gap
    return weight


@njit(cache=True, error_model="numpy")
def backed_up(value, g, q, pos, cost, decay, ns, strides, offsets, dims, frac, offs):
    """cost + decay·V(arrival), solved for V(g) where the arrival's cell holds g itself:
    v = (cost + decay·(I − w v_old)) / (1 − decay·w), so slow states that stay inside their
    own cell for many horizons converge in one backup instead of 1/(1 − decay·w).
    ``dims`` (tables,) the axes of each table, as ``offsets`` (tables + 1,) its first index."""
    interp = value_at(value, q, pos, ns, strides, offsets, dims, frac, offs)
    w = _self_weight(g, q, pos, ns, strides, offsets, dims)
    return (cost + decay * (interp - w * value[g])) / (1.0 - decay * w)


@njit(cache=True, error_model="numpy")
def _start(q, s0, feet, u, cur, c):
    for i in range(4):
        cur[i] = s0[i]
    c[0], c[1], c[2], c[3], c[4] = q, feet[0], feet[1], u[0], u[1]


@njit(parallel=True, cache=True, error_model="numpy")
def improve(value, value_new, policy, arr_phase, arr_pos, arr_cost, arr_decay, p, w, lowers,
            spacings, ns, strides, offsets, target, k_lo, k_hi, k_scale, samples, seed,
            iteration, incumbent, threshold, chunks, node_lo, node_hi, dt, substeps):
    """One improvement sweep over nodes ``node_lo`` to ``node_hi`` - 1; returns (max, sum)
    of the absolute value changes."""
    size = node_hi - node_lo
    decay_dt = np.exp(-w[costs.MU_T] * dt)
    worst = np.zeros(chunks)
    total = np.zeros(chunks)
    for ch in prange(chunks):
        e, pos, frac = np.empty(5), np.empty(5), np.empty(5)
        offs = np.empty(5, dtype=np.int64)
        s0, cur, feet, u = np.empty(4), np.empty(4), np.empty(2), np.empty(4)
        c, work, log = np.empty(5), np.empty((7, 4)), np.empty((MAX_EVENTS, 2))
        for g in range(node_lo + ch * size // chunks, node_lo + (ch + 1) * size // chunks):
            if target[g]:
                value_new[g] = 0.0
                continue
            q = phase_of(g, offsets)
            d = q + 3
            state_at(g - offsets[q], lowers[q, :d], spacings[q, :d], ns[q, :d], e[:d])
            if not decode(q, e[:d], p, s0, feet):
                value_new[g] = value[g]
                continue
            best = value[g]
            u[2], u[3] = np.pi / 2, np.inf
            opening, opened = False, np.inf
            first = 1 if incumbent else 0
            draws = 1 if q == FLIGHT else first + samples
            for k in range(draws):
                for j in range(2):
                    u[j] = k_scale * (policy[g, j] if k < first else
                                      biased_draw(uniform(seed, iteration, g, 2 * k + j),
                                                      k_lo, k_hi))
                _start(q, s0, feet, u, cur, c)
                nq, cost = advance(cur, c, u, p, dt, substeps, w, work, log)
                if nq == FALLEN or not _arrive(nq, cur, c, lowers, spacings, ns, e, pos):
                    continue
                cand = backed_up(value, g, nq, pos, cost, decay_dt, ns, strides, offsets,
                                 PHASE_DIMS, frac, offs)
                improves = cand < best or (incumbent and k == 0 and cand <= best)
                if improves or (arr_phase[g] == NO_ARRIVAL or opening) and cand < opened:
                    # a node without an arrival takes its best candidate's, so that the
                    # evaluation sweeps carry values through it before it improves
                    opening = not improves
                    opened = cand
                    if improves:
                        best = cand
                    policy[g, 0], policy[g, 1] = u[0] / k_scale, u[1] / k_scale
                    arr_phase[g], arr_cost[g], arr_decay[g] = nq, cost, decay_dt
                    for i in range(nq + 3):
                        arr_pos[g, i] = pos[i]
            if q < DOUBLE:
                t = uniform(seed, iteration, g, 1 << 20) * dt
                u[0], u[1] = policy[g, 0] * k_scale, policy[g, 1] * k_scale
                _start(q, s0, feet, u, cur, c)
                steps = max(1, int(np.ceil(substeps * t / dt)))
                nq, cost = advance(cur, c, u, p, t, steps, w, work, log)
                if nq != FALLEN and nq < DOUBLE and cur[1] < p[LEG]:
                    touch_down(c, cur[0] + np.sqrt(p[LEG] ** 2 - cur[1] ** 2), 0.0)
                    nq += 1
                    if _arrive(nq, cur, c, lowers, spacings, ns, e, pos):
                        decay = np.exp(-w[costs.MU_T] * t)
                        cand = backed_up(value, g, nq, pos, cost, decay, ns, strides, offsets,
                                         PHASE_DIMS, frac, offs)
                        if cand < best - threshold:
                            best = cand
                            arr_phase[g], arr_cost[g], arr_decay[g] = nq, cost, decay
                            for i in range(nq + 3):
                                arr_pos[g, i] = pos[i]
            value_new[g] = best
            change = abs(best - value[g])
            worst[ch] = max(worst[ch], change)
            total[ch] += change
    return worst.max(), total.sum()


@njit(parallel=True, cache=True, error_model="numpy")
def evaluate(value, value_new, arr_phase, arr_pos, arr_cost, arr_decay, ns, strides, offsets,
             dims, target, chunks):
    """One policy-evaluation sweep over the cached arrivals; returns (max, sum) of changes.
    Tables q have ``dims[q]`` axes (PHASE_DIMS for the three phases)."""
    size = value.shape[0]
    worst = np.zeros(chunks)
    total = np.zeros(chunks)
    for ch in prange(chunks):
        pos, frac = np.empty(5), np.empty(5)
        offs = np.empty(5, dtype=np.int64)
        for g in range(ch * size // chunks, (ch + 1) * size // chunks):
            q = arr_phase[g]
            if target[g] or q == NO_ARRIVAL:
                value_new[g] = 0.0 if target[g] else value[g]
                continue
            for i in range(dims[q]):
                pos[i] = arr_pos[g, i]
            cand = backed_up(value, g, q, pos, arr_cost[g], arr_decay[g], ns, strides, offsets,
                             dims, frac, offs)
            best = min(value[g], cand)
            value_new[g] = best
            change = value[g] - best
            worst[ch] = max(worst[ch], change)
            total[ch] += change
    return worst.max(), total.sum()
