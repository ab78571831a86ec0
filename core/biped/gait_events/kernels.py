"""The gait-event DP's improvement sweep (Numba, parallel over the nodes of all surfaces).

Per node s of surface q and sweep, ``samples`` random controls of that surface (``draw``), each simulated to the next gait event (``core.models.smm.event_map``):

    c = cost(interval) + e^(−μ_t T) V_q'(s')              (thesis Algorithm 1, per event)

with the values only going down, as in the continuous-time sweep. The arrival of each node's
best candidate is cached for the shared evaluation sweep (``core.biped.kernels.evaluate``).
Target nodes keep the value 0 but still learn a control: the best way back into the target,
held in ``ret``, so a rollout can go on from the target.
"""

import numpy as np
from numba import njit, prange

from core.biped.kernels import NO_ARRIVAL, SNAP, backed_up, biased_draw, phase_of
from core.dp.kernels import uniform
from core.interpolation import locate, state_at
from core.models.smm.event_costs import event_cost
from core.models.smm.event_map import (ANGLE, DAMP, EVENT_LOG, FA, FAILED, K_STANCE, K_SWING,
                                       N_STATS, SSA, SSI, TRACE_COLUMNS, encode,
                                       next_event)

_NO_PERIODIC = np.zeros(5, dtype=np.int64)


@njit(cache=True, error_model="numpy")
def draw(q, bounds, seed, iteration, g, k, u):
    """Control ``k`` of node ``g`` in sweep ``iteration`` within ``bounds`` (4, 2): landing
    angles uniform, stiffness and damping at either bound a quarter of the time each (as in
    the continuous-time sweep: holding a leg at its stiffest and most dissipative is what
    keeps a hard landing above the leg-length limit); NaN for controls the surface lacks."""
    for j in range(4):
        used = j == ANGLE if q == FA else (j == K_STANCE or j == DAMP if q == SSI else True)
        r = uniform(seed, iteration, g, 4 * k + j)
        if not used:
            u[j] = np.nan
        elif j == ANGLE:
            u[j] = bounds[j, 0] + r * (bounds[j, 1] - bounds[j, 0])
        else:
            u[j] = biased_draw(r, bounds[j, 0], bounds[j, 1])


@njit(cache=True, error_model="numpy")
def arrive(q, cur, c, lowers, spacings, ns, dims, e, pos):
    """Encode an arrival on surface ``q`` and locate it; False when it lies off the grid."""
    d = dims[q]
    encode(q, cur, c, e[:d])
    for i in range(d):
        upper = lowers[q, i] + spacings[q, i] * (ns[q, i] - 1)
        if not lowers[q, i] - SNAP <= e[i] <= upper + SNAP:
            return False
    locate(e[:d], lowers[q, :d], spacings[q, :d], ns[q, :d], _NO_PERIODIC[:d], 1, pos[:d])
    return True


@njit(parallel=True, cache=True, error_model="numpy")
def improve(value, value_new, ret, policy, arr_phase, arr_pos, arr_cost, arr_decay, p, w,
            lowers, spacings, ns, strides, offsets, dims, target, bounds, k_scale, samples,
            seed, iteration, chunks, step, max_interval, min_leg):
    """One improvement sweep; returns (max, sum) of the absolute value changes. ``policy``
    (size, 4) is stored in m g / l0 (stiffnesses, damping) and rad (landing angle)."""
    size = value.shape[0]
    worst = np.zeros(chunks)
    total = np.zeros(chunks)
    for ch in prange(chunks):
        e, arrival, pos, frac = np.empty(5), np.empty(5), np.empty(5), np.empty(5)
        offs = np.empty(5, dtype=np.int64)
        cur, c, u, pp = np.empty(4), np.empty(5), np.empty(4), np.empty(4)
        work, stats, log = np.empty((7, 4)), np.empty(N_STATS), np.empty((EVENT_LOG, 3))
        no_trace = np.empty((0, TRACE_COLUMNS))
        for g in range(ch * size // chunks, (ch + 1) * size // chunks):
            q = phase_of(g, offsets)
            d = dims[q]
            state_at(g - offsets[q], lowers[q, :d], spacings[q, :d], ns[q, :d], e[:d])
            best = ret[g] if target[g] else value[g]
            opening, opened = False, np.inf
            for k in range(samples):
                draw(q, bounds, seed, iteration, g, k, u)
                nq, _ = next_event(q, e[:d], u, p, step, max_interval, min_leg, work, pp, cur,
                                   c, stats, no_trace, log)
                if nq == FAILED or not arrive(nq, cur, c, lowers, spacings, ns, dims, arrival, pos):
                    continue
                cost, decay = event_cost(stats, cur[2], p, w)
                cand = backed_up(value, g, nq, pos, cost, decay, ns, strides, offsets, dims,
                                 frac, offs)
                improves = cand < best
                if improves or (arr_phase[g] == NO_ARRIVAL or opening) and cand < opened:
                    # as in the continuous sweep: a node without an arrival takes its best
                    # candidate's, so evaluation sweeps carry values through it
                    opening = not improves
                    opened = cand
                    if improves:
                        best = cand
                    for j in range(4):
                        scale = 1.0 if j == ANGLE else k_scale
                        policy[g, j] = u[j] / scale
                    arr_phase[g], arr_cost[g], arr_decay[g] = nq, cost, decay
                    for i in range(dims[nq]):
                        arr_pos[g, i] = pos[i]
            if target[g]:
                ret[g] = best
                value_new[g] = 0.0
                continue
            value_new[g] = best
            change = abs(best - value[g])
            worst[ch] = max(worst[ch], change)
            total[ch] += change
    return worst.max(), total.sum()


__all__ = ["SSA", "SSI", "arrive", "draw", "improve"]
