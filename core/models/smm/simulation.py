"""Phase-aware simulation of the biped spring-mass model over one control horizon.

``advance`` is the kernel the DP and the rollouts share: RK4 through touchdown and takeoff
events, with the discounted running cost of ``core.models.smm.costs`` summed along the way.
``simulate`` wraps it with Cartesian inputs and outputs for callers outside Numba loops.
"""

import numpy as np
from numba import njit

from core.models.smm import costs
from core.models.smm.costs import MU_T
from core.models.smm.dynamics import (DOUBLE, FALLEN, LANDING_ANGLE, LEG, MAX_EVENTS,
                                      PLACE_TIME, TOUCHDOWN, event_value, locate_event,
                                      rk4_step, take_off, touch_down)

TIME_COST = costs.weights("time")


@njit(cache=True, error_model="numpy")
def advance(cur, c, u, p, dt, substeps, w, work, log):
    """Advance state ``cur`` (4,) with contacts ``c`` (5,) over ``dt``, both in place.

    u = (k_0, k_1, α, t_place) as in ``simulate``; ``w`` the cost weights; ``work`` (7, 4)
    scratch; events go to ``log`` (MAX_EVENTS, 2) as (time, code) rows, NaN after the last.
    Returns (phase, discounted cost); FALLEN once the mass reaches the ground.
    """
    nxt, probe = work[5], work[6]
    log[:] = np.nan
    n_events = 0
    phase = int(c[0])
    swing = phase < DOUBLE
    new_k = u[phase] if swing else 0.0
    alpha = u[LANDING_ANGLE]
    h_nominal = dt / substeps
    time_kind = int(w[costs.KIND]) == costs.TIME
    cost = 0.0
    t = 0.0
    while t < dt * (1.0 - 1e-12):
        if swing and u[PLACE_TIME] <= t and event_value(TOUCHDOWN, cur, c, alpha, p) >= 0.0:
            touch_down(c, cur[0] + cur[1] / np.tan(alpha), new_k)
            if n_events < MAX_EVENTS:
                log[n_events, 0], log[n_events, 1] = t, TOUCHDOWN
            n_events += 1
            swing = False
        h = min(h_nominal, dt - t)
        if swing and t < u[PLACE_TIME] < t + h:
            h = u[PLACE_TIME] - t  # the swing leg becomes available on a step boundary
        rk4_step(cur, c, p, h, work, nxt)
        first, when = -1, h
        for event in range(3):
            active = (event == TOUCHDOWN and swing and u[PLACE_TIME] <= t) or event < c[0]
            if active and event_value(event, nxt, c, alpha, p) >= 0.0:
                at = locate_event(event, cur, c, alpha, p, h, work, probe)
                if first < 0 or at < when:
                    first, when = event, at
        if first >= 0:
            h = when
            rk4_step(cur, c, p, h, work, nxt)
        if not time_kind:
            cost += np.exp(-w[MU_T] * t) * costs.rate(cur, c, p, w) * h
        if first == TOUCHDOWN:
            touch_down(c, nxt[0] + p[LEG] * np.cos(alpha), new_k)
            swing = False
        elif first >= 0:
            take_off(c, first)
        if first >= 0:
            if n_events < MAX_EVENTS:
                log[n_events, 0], log[n_events, 1] = t + h, first
            n_events += 1
        for i in range(4):
            cur[i] = nxt[i]
        t += h
        if cur[1] <= 0.0:
            return FALLEN, cost
    if time_kind:
        cost = costs.time_cost(t, w)
    return int(c[0]), cost


@njit(cache=True, error_model="numpy")
def simulate(phase, s, feet, u, p, dt, substeps, out, out_feet, log):
    """Advance the biped from ``phase`` and state ``s`` over ``dt``; return the new phase.

    s: (4,) Cartesian (x, z, ẋ, ż); feet: (2,) foot x of the stance slots (unused ones are
    ignored); u: (4,) controls (k_0, k_1, α, t_place): the stiffness of each stance slot at the
    start, then of a landing leg in the next slot; the swing leg (only when phase < DOUBLE)
    may touch down at landing angle α once, from t_place (s) after the start on; t_place ≥ dt
    keeps it in the air. A leg placed while the mass is already below l0 sin α lands at once,
    compressed, on the ground point of its ray at angle α. RK4 steps of dt / substeps.
    Writes the state and the stance feet (NaN for free slots) into ``out`` (4,) and
    ``out_feet`` (2,), and the events into ``log`` (MAX_EVENTS, 2) as (time, code) rows, NaN
    after the last. A mass that reaches the ground returns FALLEN with a NaN state.
    """
    work = np.empty((7, 4))
    c = np.array([float(phase), feet[0], feet[1], u[0], u[1]])
    for i in range(4):
        out[i] = s[i]
    new_phase, _ = advance(out, c, u, p, dt, substeps, TIME_COST, work, log)
    if new_phase == FALLEN:
        out[:] = np.nan
        out_feet[:] = np.nan
        return FALLEN
    for i in range(2):
        out_feet[i] = c[1 + i] if i < new_phase else np.nan
    return new_phase
