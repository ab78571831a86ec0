"""Event-to-event maps of the biped spring-mass model (thesis Sec. 3.5.2, Fig. 3.8).

Controls change only at three gait events, each a surface of the state space with its own
duplicate-free encoding:

    FA   flight apex              (z, ẋ)          ż = 0 in flight
    SSI  start of single support  (α, l, ẋ, ż)    after a touchdown from flight, or after the
                                                   takeoff that ends double support
    SSA  single-support apex      (α, l, ẋ)       ż crosses zero downwards in single support

``next_event`` simulates from one surface under that surface's control until the next one:

    FA  → SSI   the swing leg, held at landing angle α, touches down
    SSI → SSA   the apex of single support, or → FA: takeoff, then the apex of the flight
    SSA → SSI   the swing leg touches down and double support ends with a takeoff, or the
                stance leg takes off first and the swing leg lands from the flight

so FA and SSA lead only to SSI and SSI chooses between FA and SSA, as Fig. 3.8 draws it.
Legs are spring-dampers, F = k (l0 − l) + b (l0 − l) l̇, with one damping b for the stance
legs of an interval. The control is u = (k_stance, k_swing, b, α) in N/m, N/m, N·s/m² and
rad: FA uses α, SSI k_stance and b, SSA all four (k_swing is the landing leg's stiffness).
A swing leg must clear the ground at the event (z > l0 sin α); a control that would plant it
at once, a stance leg compressed below ``min_leg`` (the kinematic limit the ATRIAS-safe
bounds of Table 3.2 stand for), a takeoff that leaves the mass falling with no apex ahead, a
fall, and an interval longer than ``max_time`` all end in FAILED.

The interval's figures go to ``stats`` (N_STATS,): its duration, the impulse ∫F dt and stance
time of the leg in stance at the start (A) and of the landing leg (B), the positive work
∫max(F l̇, 0) dt of both, and the forward distance covered — what the event costs of eq.
3.13–3.16 need (``core.models.smm.event_costs``).
"""

import numpy as np
from numba import njit

from core.models.smm.dynamics import (APEX, DAMPING, LEG, TOUCHDOWN, event_value, leg_force,
                                      locate_event, rk4_step, take_off, touch_down)

FAILED, FA, SSI, SSA = -1, 0, 1, 2
SURFACES = ("flight_apex", "single_start", "single_apex")
SURFACE_DIM = (2, 4, 3)
K_STANCE, K_SWING, DAMP, ANGLE = range(4)
ELAPSED, IMPULSE_A, IMPULSE_B, CONTACT_A, CONTACT_B, WORK, DISTANCE = range(7)
N_STATS = 7
# trace rows: time, x, z, ẋ, ż, phase, force per stance slot, foot x per stance slot
TRACE_COLUMNS = 10
EVENT_LOG = 4  # touchdowns and takeoffs one interval can hold
LOG_TOUCHDOWN, LOG_TAKEOFF = 0, 1


@njit(cache=True, error_model="numpy")
def start(surface, e, p, s, c):
    """The Cartesian state ``s`` (4,) and contacts ``c`` (5,) of encoding ``e`` on ``surface``,
    with the mass at x = 0; False when the encoding is not a state the model can be in."""
    c[:] = 0.0
    c[1], c[2] = np.nan, np.nan
    s[0] = 0.0
    if surface == FA:
        s[1], s[2], s[3] = e[0], e[1], 0.0
        return e[0] > 0.0
    alpha, length = e[0], e[1]
    s[1], s[2] = length * np.sin(alpha), e[2]
    s[3] = e[3] if surface == SSI else 0.0
    c[0], c[1] = 1.0, length * np.cos(alpha)
    return 0.0 < alpha < np.pi and 0.0 < length <= p[LEG]


@njit(cache=True, error_model="numpy")
def encode(surface, s, c, e):
    """Encoding of state ``s`` with contacts ``c`` on ``surface`` (single support's foot in c[1])."""
    if surface == FA:
        e[0], e[1] = s[1], s[2]
        return
    ahead = c[1] - s[0]
    e[0] = np.arctan2(s[1], ahead)
    e[1] = np.sqrt(ahead * ahead + s[1] * s[1])
    e[2] = s[2]
    if surface == SSI:
        e[3] = s[3]


@njit(cache=True, error_model="numpy")
def _leg_figures(s, c, slot, p):
    """(force, power F·l̇) of stance ``slot``."""
    dx = s[0] - c[1 + slot]
    force = leg_force(dx, s[1], s[2], s[3], c[3 + slot], p)
    rate = (dx * s[2] + s[1] * s[3]) / np.sqrt(dx * dx + s[1] * s[1])
    return force, force * rate


@njit(cache=True, error_model="numpy")
def _accumulate(cur, nxt, c, a_in, p, h, stats):
    """Trapezoidal impulse, stance time and positive work of each stance leg over one step;
    ``a_in``: leg A is still in stance (in slot 0, so B is in slot 1), else B is in slot 0."""
    for slot in range(int(c[0])):
        f0, w0 = _leg_figures(cur, c, slot, p)
        f1, w1 = _leg_figures(nxt, c, slot, p)
        leg = slot if a_in else 1
        stats[IMPULSE_A + leg] += 0.5 * (f0 + f1) * h
        stats[CONTACT_A + leg] += h
        stats[WORK] += 0.5 * (max(w0, 0.0) + max(w1, 0.0)) * h


@njit(cache=True, error_model="numpy")
def _shortest_leg(s, c):
    shortest = np.inf
    for slot in range(int(c[0])):
        dx = s[0] - c[1 + slot]
        shortest = min(shortest, np.sqrt(dx * dx + s[1] * s[1]))
    return shortest


@njit(cache=True, error_model="numpy")
def _record(trace, row, t, s, c, p):
    if row >= trace.shape[0]:
        return
    trace[row, 0] = t
    for i in range(4):
        trace[row, 1 + i] = s[i]
    n = int(c[0])
    trace[row, 5] = n
    for slot in range(2):
        trace[row, 6 + slot] = _leg_figures(s, c, slot, p)[0] if slot < n else 0.0
        trace[row, 8 + slot] = c[1 + slot] if slot < n else np.nan


@njit(cache=True, error_model="numpy")
def _log(log, n_log, t, kind, foot):
    if n_log < log.shape[0]:
        log[n_log, 0], log[n_log, 1], log[n_log, 2] = t, kind, foot
    return n_log + 1


@njit(cache=True, error_model="numpy")
def _first_event(surface, cur, nxt, c, armed, alpha, p, h, work, probe):
    """(event, step length) of the earliest event inside the step cur → nxt; (-1, h) if none."""
    first, when = -1, h
    for event in range(4):
        if event == TOUCHDOWN:
            active = armed
        elif event == APEX:  # only SSI looks for an apex, and only while the mass rises
            active = surface == SSI and cur[3] > 0.0 and c[0] < 2.0
        else:
            active = event < c[0]
        if active and event_value(event, nxt, c, alpha, p) >= 0.0:
            at = locate_event(event, cur, c, alpha, p, h, work, probe)
            if first < 0 or at < when:
                first, when = event, at
    return first, when


@njit(cache=True, error_model="numpy")
def next_event(surface, e, u, model, h, max_time, min_leg, work, pp, cur, c, stats, trace, log):
    """Simulate from encoding ``e`` of ``surface`` under ``u`` to the next gait event.

    ``model`` the packed parameters (its damping is replaced by u[DAMP]); ``h`` the RK4 step;
    ``min_leg`` the shortest a stance leg may get (checked at every step);
    ``work`` (7, 4) and ``pp`` (4,) scratch. On return ``cur`` (4,) and ``c`` (5,) hold the
    arrival state and contacts, ``stats`` the interval's figures, ``trace`` (rows,
    TRACE_COLUMNS) one row per step from the start (rows past its end are dropped) and
    ``log`` (EVENT_LOG, 3) its touchdowns and takeoffs as (time, kind, foot x), NaN after the
    last. Returns (arrival surface or FAILED, trace rows written).
    """
    for i in range(4):
        pp[i] = model[i]
    pp[DAMPING] = u[DAMP]
    stats[:] = 0.0
    log[:] = np.nan
    if not start(surface, e, pp, cur, c):
        return FAILED, 0
    nxt, probe = work[5], work[6]
    alpha = u[ANGLE]
    armed = surface != SSI
    if armed and event_value(TOUCHDOWN, cur, c, alpha, pp) >= 0.0:
        return FAILED, 0
    if surface != FA:
        c[3] = u[K_STANCE]
    a_in = surface != FA  # leg A, in stance at the start, holds slot 0 until it takes off
    x_start = cur[0]
    _record(trace, 0, 0.0, cur, c, pp)
    rows, n_log = 1, 0
    t = 0.0
    while t < max_time:
        step = min(h, max_time - t)
        rk4_step(cur, c, pp, step, work, nxt)
        first, when = _first_event(surface, cur, nxt, c, armed, alpha, pp, step, work, probe)
        if first >= 0:
            step = when
            rk4_step(cur, c, pp, step, work, nxt)
        _accumulate(cur, nxt, c, a_in, pp, step, stats)
        for i in range(4):
            cur[i] = nxt[i]
        t += step
        stats[ELAPSED], stats[DISTANCE] = t, cur[0] - x_start
        if cur[1] <= 0.0 or _shortest_leg(cur, c) < min_leg:
            return FAILED, rows
        arrival = -2  # still between events
        if first == TOUCHDOWN:
            foot = cur[0] + pp[LEG] * np.cos(alpha)
            touch_down(c, foot, u[K_SWING])
            armed = False
            n_log = _log(log, n_log, t, LOG_TOUCHDOWN, foot)
            if c[0] == 1.0:  # landed from a flight
                arrival = SSI
        elif first == APEX:
            arrival = SSA if c[0] == 1.0 else FA
        elif first >= 0:
            n_log = _log(log, n_log, t, LOG_TAKEOFF, c[1 + first])
            if first == 0:
                a_in = False
            take_off(c, first)
            if c[0] == 1.0:  # double support ended
                arrival = SSI
            elif surface == SSI and cur[3] <= 0.0:
                arrival = FAILED  # a flight that only falls reaches no gait event
        _record(trace, rows, t, cur, c, pp)
        rows += 1
        if arrival != -2:
            return arrival, rows
    return FAILED, rows


__all__ = ["ANGLE", "CONTACT_A", "CONTACT_B", "DAMP", "DISTANCE", "ELAPSED", "EVENT_LOG", "FA",
           "FAILED", "IMPULSE_A", "IMPULSE_B", "K_STANCE", "K_SWING", "N_STATS", "SSA", "SSI",
           "SURFACES", "SURFACE_DIM", "TRACE_COLUMNS", "WORK", "encode", "next_event", "start"]
