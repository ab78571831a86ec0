"""RABBIT walking under the HZD controller, applied every δt (Anjidani et al. 2017, App. A).

The controller runs at every sample and its torques are held while one RK4 step of δt
integrates the plant. When the swing foot ends an interval below the ground and ahead of the
stance foot, the interval is integrated again, finer around the strike (the paper's smaller time
resolution at impact): the sample's torques held up to the last ``impact_dt`` step that a
linear guess from the two heights puts before the crossing, then steps of ``impact_dt``, each
with fresh torques, until the foot is below the ground; there the impact map Δ is applied and
one step with fresh torques finishes the interval.

At every sample the walk records the torques, the stance foot's contact force and z̈; at
every impact the strike's impulse, the lift-off velocity, the step length and the hybrid zero
dynamics statistics of the gait (``zero_dynamics``). In the test phase (``mu`` finite) a
slipping or lifting stance foot, a strike the ground cannot hold and a stance foot that does not
lift off end the walk; so do, in both phases, a singular decoupling matrix, a falling hip and
walking backwards: the hip moving backwards along the ground. (Not ż ≤ 0: just after a strike
the new stance knee can spin fast enough to turn z back for a moment while the body still
rotates forward over the foot; a ż test forbids strikes near the end of a step.)
"""

import numpy as np
from numba import njit, prange

from core.integration import rk4_from
from core.models.rabbit.dynamics import (N, T_QDD, _accelerations, _contact_force,
                                         _point_state, com_lever, hip_lever, swing_foot,
                                         swing_foot_on_ground, to_ground)
from core.models.rabbit.hzd import _DYN, C, LAST_TRIG, NB, SINGULAR, WORK, evaluate
from core.models.rabbit.impact import impact
from core.no_refcount import no_refcount
from core.models.rabbit.zero_dynamics import TABLE, statistics, table

# walk outcomes
(RAN, SINGULAR_CONTROL, FELL, BACKWARDS, STANCE_SLIP, STRIKE_SLIP, NO_LIFT_OFF, NOT_FINITE,
 POST_STRIKE_SLIP) = range(9)
OUTCOMES = ("ran", "singular decoupling matrix", "fell (hip too low)", "walked backwards",
            "stance foot slipped or lifted", "strike slipped or pulled", "stance foot did not lift off",
            "state not finite", "new stance foot slipped or lifted just after a strike")
SAMPLE_FAILURES = (SINGULAR_CONTROL, FELL, BACKWARDS, STANCE_SLIP)   # found at a filled sample record


def recorded(done: int, outcome: int) -> int:
    """Sample records a walk filled: ``done``, and the failing sample's too if it failed at one."""
    return done + 1 if outcome in SAMPLE_FAILURES else done
# columns of the impact records
(I_TIME, I_SAMPLE, I_Z_MINUS, I_Z_PLUS, I_FT, I_FN, I_VT, I_VN, I_LENGTH,
 I_DELTA2, I_V_MINUS, I_V_MAX, I_CR) = range(13)
I_POST_U, I_POST_FT, I_POST_FN, I_POST = 13, 17, 18, 19   # just after the strike: torques (4),
                                                          # stance force, the state (10)
IMPACT_COLUMNS = ("time", "sample", "z_minus", "z_plus", "impulse_tangential", "impulse_normal",
                  "lift_off_tangential", "lift_off_normal", "step_length", "delta_zero_sq",
                  "v_zero_minus", "v_zero_max", "cr", "post_u1", "post_u2", "post_u3", "post_u4",
                  "post_stance_tangential", "post_stance_normal") \
    + tuple(f"post_x{i}" for i in range(1, 11))
IMPACT_SIZE = len(IMPACT_COLUMNS)
# columns of the per-sample records (besides the state)
S_U, S_FT, S_FN, S_ZDD, S_HIP = 0, 4, 5, 6, 7
SAMPLE_COLUMNS = ("u1", "u2", "u3", "u4", "stance_tangential", "stance_normal", "z_ddot", "hip_height")
SAMPLE_SIZE = 8


@njit(cache=True, error_model="numpy")
def _struck(x, p):
    """The swing foot is below the ground, ahead of the stance foot and moving down (a foot
    that Δ has just left on the ground rises or stays: it does not strike again)."""
    along, above = swing_foot_on_ground(x, p)
    if not (above < 0.0 and along > 0.0):
        return False
    _, _, vx, vz = swing_foot(x, p)
    return to_ground(p, vx, vz)[1] < 0.0


@njit(cache=True, error_model="numpy")
def _record_impact(x, ctrl, p, context, k1, zs, V, t, j, mu, row, post):
    """Apply Δ to ``x`` into ``post``, with fresh torques there (context[0], k1 = ẋ), and
    fill the impact record; returns an outcome."""
    z_minus = 0.0
    for a in range(N):
        z_minus += C[a] * x[a]
    fx, fz, _, _ = swing_foot(x, p)
    ft, fn, vt, vn = impact(x, p, post)
    z_plus = 0.0
    for a in range(N):
        z_plus += C[a] * post[a]
    row[I_TIME], row[I_SAMPLE], row[I_Z_MINUS], row[I_Z_PLUS] = t, j, z_minus, z_plus
    row[I_FT], row[I_FN], row[I_VT], row[I_VN] = ft, fn, vt, vn
    row[I_LENGTH] = np.sqrt(fx * fx + fz * fz)
    stats = np.empty(4)
    statistics(ctrl, p, zs, V, z_plus, z_minus, stats)
    row[I_DELTA2], row[I_V_MINUS], row[I_V_MAX], row[I_CR] = stats[0], stats[1], stats[2], stats[3]
    row[I_POST:I_POST + 2 * N] = post
    _control(post, ctrl, p, context, k1)
    ft1, fn1 = _stance_force(context, k1[N:], p)
    row[I_POST_U:I_POST_U + NB] = context[0]
    row[I_POST_FT], row[I_POST_FN] = ft1, fn1
    if np.isfinite(mu):
        if fn <= 0.0 or abs(ft) > mu * fn:
            return STRIKE_SLIP
        if vn <= 0.0:
            return NO_LIFT_OFF
        if fn1 <= 0.0 or abs(ft1) > mu * fn1:      # at the strike's record, not a sample's
            return POST_STRIKE_SLIP
    return RAN


@no_refcount
def _sample(x, ctrl, p, mu, hip_min, rec, context, dx):
    """Fresh torques at ``x`` into context[0] and ẋ under them into ``dx``; fill the sample's
    record and return an outcome."""
    for v in x:
        if not np.isfinite(v):
            return NOT_FINITE
    det = _control(x, ctrl, p, context, dx)
    u, qdd = context[0], dx[N:]
    ft, fn = _stance_force(context, qdd, p)
    zdd = 0.0
    for a in range(N):
        zdd += C[a] * qdd[a]
    hx, hz, hvx, hvz = _point_state(x, context[1], LAST_TRIG, context[2][1])
    for j in range(NB):
        rec[S_U + j] = u[j]
    rec[S_FT], rec[S_FN], rec[S_ZDD] = ft, fn, zdd
    rec[S_HIP] = to_ground(p, hx, hz)[1]
    if not det > SINGULAR:
        return SINGULAR_CONTROL
    if rec[S_HIP] < hip_min:
        return FELL
    if to_ground(p, hvx, hvz)[0] <= 0.0:
        return BACKWARDS
    if np.isfinite(mu) and (fn <= 0.0 or abs(ft) > mu * fn):
        return STANCE_SLIP
    return RAN


@no_refcount
def _stance_force(context, qdd, p):
    """The stance foot's contact force at the state ``_control`` last saw, from the sines and
    cosines the controller left in its scratch, under q̈ = ``qdd``."""
    return _contact_force(context[1], LAST_TRIG, qdd, context[2][0], p)


@no_refcount
def _held(x, context, p, dx):
    """ẋ of the plant with the torques held: ``context`` = (u, WORK scratch numbers, levers)."""
    u, work, _ = context
    _accelerations(x, u, p, work, _DYN)
    for a in range(N):
        dx[a] = x[N + a]
        dx[N + a] = work[_DYN + T_QDD + a]


@no_refcount
def _control(x, ctrl, p, context, k1):
    """Fresh torques at ``x`` into context[0], and k1 = ẋ under them; returns the decoupling
    matrix's scaled |det|."""
    det = evaluate(x, ctrl, p, context[0], k1[N:], context[1])
    for a in range(N):
        k1[a] = x[N + a]
    return det


@njit(cache=True, error_model="numpy")
def _through_strike(x, nxt, k1, ctrl, context, p, dt, fine, j, zs, V, mu, row, post, k2, k3, k4,
                    tmp):
    """Integrate the sample interval from ``x`` (held torques context[0], k1 = ẋ) again into
    ``nxt``, finer around the strike (see the module's doc). Returns the strike's outcome, or
    −1 if the fine steps find no strike."""
    h = dt / fine
    h0, h1 = swing_foot_on_ground(x, p)[1], swing_foot_on_ground(nxt, p)[1]
    skip = min(max(int(fine * h0 / (h0 - h1)) - 1, 0), fine - 1)
    nxt[:] = x
    if skip > 0:
        rk4_from(_held, nxt, k1, context, p, skip * h, k2, k3, k4, tmp)
        if _struck(nxt, p):                    # the guess overshot: start again from x
            nxt[:] = x
            skip = 0
    outcome = -1
    k = skip
    while k < fine:
        if k > 0:
            _control(nxt, ctrl, p, context, k1)
        rk4_from(_held, nxt, k1, context, p, h, k2, k3, k4, tmp)
        k += 1
        if _struck(nxt, p):
            outcome = _record_impact(nxt, ctrl, p, context, k1, zs, V, (j * fine + k) * h, j, mu,
                                     row, post)
            nxt[:] = post
            break
    if k < fine and outcome == RAN:             # the torques of the post-impact state
        rk4_from(_held, nxt, k1, context, p, (fine - k) * h, k2, k3, k4, tmp)
    return outcome


@njit(cache=True, error_model="numpy")
def walk(x0, ctrl, p, dt, impact_dt, mu, hip_min, max_impacts, states, samples, impacts):
    """Walk from ``x0`` for up to ``samples.shape[0]`` samples or ``max_impacts`` impacts.

    ``states`` (n+1, 10) gets the state at every sample time, ``samples`` (n, 8) the
    ``SAMPLE_COLUMNS``, ``impacts`` (max_impacts, IMPACT_SIZE) the ``IMPACT_COLUMNS``. Returns
    (samples done, impacts, outcome); the rows after those are untouched.
    """
    zs, V = np.empty(TABLE), np.empty(TABLE)
    table(ctrl, p, zs, V)
    fine = max(1, int(round(dt / impact_dt)))
    k1, k2, k3, k4, tmp = np.empty(2 * N), np.empty(2 * N), np.empty(2 * N), np.empty(2 * N), np.empty(2 * N)
    levers = np.empty((2, N))                 # the com_lever and the hip_lever
    com_lever(p, levers[0])
    hip_lever(p, levers[1])
    context = (np.empty(NB), np.empty(WORK), levers)
    x = x0.copy()
    nxt, post = np.empty(2 * N), np.empty(2 * N)
    states[0] = x
    n_imp = 0
    for j in range(samples.shape[0]):
        outcome = _sample(x, ctrl, p, mu, hip_min, samples[j], context, k1)
        if outcome != RAN:
            return j, n_imp, outcome
        nxt[:] = x
        rk4_from(_held, nxt, k1, context, p, dt, k2, k3, k4, tmp)
        if _struck(nxt, p) and n_imp < max_impacts:
            outcome = _through_strike(x, nxt, k1, ctrl, context, p, dt, fine, j, zs, V, mu,
                                      impacts[n_imp], post, k2, k3, k4, tmp)
            if outcome >= 0:
                n_imp += 1
                if outcome != RAN:
                    states[j + 1] = nxt
                    return j + 1, n_imp, outcome
        x[:] = nxt
        states[j + 1] = x
        if n_imp >= max_impacts:
            return j + 1, n_imp, RAN
    return samples.shape[0], n_imp, RAN


@njit(cache=True, parallel=True, error_model="numpy")
def walk_batch(x0, ctrls, p, dt, impact_dt, mu, hip_min, max_impacts, states, samples, impacts,
               done):
    """``walk`` for every row of ``ctrls`` in parallel; ``done`` (K, 3) gets its returns."""
    for k in prange(ctrls.shape[0]):
        a, b, c = walk(x0, ctrls[k], p, dt, impact_dt, mu, hip_min, max_impacts, states[k],
                       samples[k], impacts[k])
        done[k, 0], done[k, 1], done[k, 2] = a, b, c
