"""A hand-tuned PD servo walking controller for the five-link biped (paper Sec. III–IV).

The paper's baseline and the source of its nominal trajectory x^d. Four PD servos track
targets that are functions of a phase s ∈ [0, 1], the progress of the stance leg's angle
θ (the foot-to-hip line from the vertical) from its value at heel strike to ``ALPHA``:

    τ1  stance knee   q2 → from its value at strike to −KNEE_PUSH (it straightens: the
                      energy lost at heel strike is put back here)
    τ2  stance hip    torso absolute angle φ3 → TORSO
    τ3  swing hip     swing thigh forward angle −φ4 → from its value at strike to SWING
    τ4  swing knee    q5 → flexes by CLEARANCE mid-swing, ends at KNEE_STRIKE

(the swing leg's blends run on s / SWING_PHASE, so that it is in front before the hip
comes down again).

Blends are smoothsteps in s, with their velocities from ṡ. Heel strike is the swing foot
crossing the ground downwards in front of the stance foot, located by bisection on the
RK4 step with the torques held, after ``MIN_STEP_TIME`` (the foot scuffs the ground at the
start of a step). The torques are held over each RK4 step of ``dt`` (a sampled servo):
with the default gains it walks for dt up to 0.005 s; at 0.01 s the servos are too stiff.
"""

import numpy as np
from numba import njit, types

from core.models.five_link.dynamics import (DYNAMICS_ROWS, N, absolute_angles, foot_lever,
                                            hip_at, point_jacobian, point_state, rk4_step,
                                            swing_foot)
from core.models.five_link.impact import impact
from core.models.five_link.params import FRICTION, LENGTH

# gait: the targets
ALPHA, TORSO, KNEE_PUSH, SWING, CLEARANCE, KNEE_STRIKE, SWING_PHASE = range(7)
GAIT = np.array([0.2, 0.0, 0.05, 0.25, 0.6, 0.15, 0.7])
# gains: Kp of τ1..τ4, then Kd of τ1..τ4
GAINS = np.array([10.0, 10.0, 5.0, 2.0, 0.2, 0.1, 0.3, 0.05])
MIN_STEP_TIME, MAX_STEP_TIME = 0.1, 1.5
HIP_MIN, TORSO_MAX = 0.2, 0.8      # a fall: hip below 0.2 m, or the torso tilted 0.8 rad

# The walk takes its controller as a first-class function of this signature, so one compiled
# walk, cached on disk, serves both controllers in every process.
_VECTOR, _MATRIX = types.float64[::1], types.float64[:, ::1]
CONTROLLER_SIGNATURE = types.void(_VECTOR, _VECTOR, types.int64, _VECTOR, _MATRIX, _VECTOR,
                                  _VECTOR)
ControllerType = types.FunctionType(CONTROLLER_SIGNATURE)


@njit(cache=True, error_model="numpy")
def leg_angle(x, p):
    """θ and θ̇ of the stance leg's foot-to-hip line (positive: hip ahead of the foot)."""
    lever = np.zeros(N)
    lever[0], lever[1] = p[LENGTH], p[LENGTH + 1]
    J = np.empty((2, N))
    hx, hz = point_jacobian(x[:N], p, lever, J)
    vx, vz = 0.0, 0.0
    for a in range(N):
        vx += J[0, a] * x[N + a]
        vz += J[1, a] * x[N + a]
    return np.arctan2(hx, hz), (hz * vx - hx * vz) / (hx * hx + hz * hz)


@njit(cache=True, error_model="numpy")
def _blend(a, b, s, sd):
    """Smoothstep from a to b and its rate for s, ṡ."""
    if s <= 0.0:
        return a, 0.0
    if s >= 1.0:
        return b, 0.0
    return a + (b - a) * s * s * (3.0 - 2.0 * s), (b - a) * 6.0 * s * (1.0 - s) * sd


@njit(cache=True, error_model="numpy")
def control(x, p, gait, gains, start, u):
    """PD torques u (4,) at state x; ``start`` holds (θ, q2, −φ4, q5) at the last strike."""
    phi, phid = np.empty(N), np.empty(N)
    absolute_angles(x[:N], phi)
    absolute_angles(x[N:], phid)
    theta, thetad = leg_angle(x, p)
    span = gait[ALPHA] - start[0]
    s = (theta - start[0]) / span
    sd = thetad / span
    knee, kneed = _blend(start[1], -gait[KNEE_PUSH], s, sd)
    # the swing leg gets there by s = SWING_PHASE, before the hip comes down again
    ss, ssd = s / gait[SWING_PHASE], sd / gait[SWING_PHASE]
    swing, swingd = _blend(start[2], gait[SWING], ss, ssd)
    sk, skd = _blend(start[3], gait[KNEE_STRIKE], ss, ssd)
    if 0.0 < ss < 1.0:
        bump = np.sin(np.pi * ss)
        sk += gait[CLEARANCE] * bump * bump
        skd += gait[CLEARANCE] * 2.0 * bump * np.cos(np.pi * ss) * np.pi * ssd
    u[0] = gains[0] * (knee - x[1]) + gains[4] * (kneed - x[N + 1])
    u[1] = gains[1] * (gait[TORSO] - phi[2]) - gains[5] * phid[2]
    u[2] = gains[2] * (-swing - phi[3]) + gains[6] * (-swingd - phid[3])
    u[3] = gains[3] * (sk - x[4]) + gains[7] * (skd - x[N + 4])


@njit(CONTROLLER_SIGNATURE, cache=True, error_model="numpy")
def pd_controller(x, p, i, start, table, settings, u):
    """The PD servo as a walking controller: ``settings`` = (gait, gains) stacked."""
    control(x, p, settings[:7], settings[7:], start, u)


@njit(CONTROLLER_SIGNATURE, cache=True, error_model="numpy")
def policy_controller(x, p, i, start, table, settings, u):
    """A time-indexed local policy u = u_i + K_i (x − x_i) (DDP, Morimoto et al. eq. 2):
    ``table`` rows (u_i (4), K_i (4×10) row-major, x_i (10)); past its last row the last
    row's policy holds."""
    row = table[min(i, table.shape[0] - 1)]
    for a in range(4):
        total = row[a]
        for b in range(2 * N):
            total += row[4 + 2 * N * a + b] * (x[b] - row[4 + 8 * N + b])
        u[a] = total


@njit(cache=True, error_model="numpy")
def _begin(x, p, start):
    start[0], _ = leg_angle(x, p)
    phi = np.empty(N)
    absolute_angles(x[:N], phi)
    start[1], start[2], start[3] = x[1], -phi[3], x[4]


@njit(types.Tuple((types.int64, types.int64, types.boolean))(
    _VECTOR, _VECTOR, ControllerType, _MATRIX, _VECTOR, types.float64, types.int64, _MATRIX,
    _MATRIX, _VECTOR, _MATRIX), cache=True, error_model="numpy")
def _walk(x0, p, controller, table, settings, dt, steps, states, torques, feet, strikes):
    """Simulate up to ``steps`` steps under ``controller(x, p, i, start, table, settings, u)``
    (i the sample index since the last strike); returns (samples, steps walked, fell)."""
    x = x0.copy()
    nxt, trial = np.empty(2 * N), np.empty(2 * N)
    zero_w = np.zeros(N)
    u = np.empty(4)
    start = np.empty(4)
    # the samples' scratch, made once: the RK4 stages and dynamics, the foot's lever and
    # Jacobian, the links' absolute angles
    stages, work = np.empty((6, 2 * N)), np.empty((DYNAMICS_ROWS, N))
    foot_at, J, phi = foot_lever(p), np.empty((2, N)), np.empty(N)
    _begin(x, p, start)
    foot = 0.0
    t_step = 0.0
    walked = 0
    k = 0
    i = 0
    while k < states.shape[0]:
        controller(x, p, i, start, table, settings, u)
        states[k] = x
        torques[k] = u
        feet[k] = foot
        k += 1
        rk4_step(x, u, zero_w, p, dt, stages, work, nxt)
        fx, fz, _, _ = point_state(nxt, p, foot_at, J)
        if t_step > MIN_STEP_TIME and fz < 0.0 <= point_state(x, p, foot_at, J)[1] and fx > 0.0:
            lo, hi = 0.0, dt       # bisection on the step length: z(lo) >= 0 > z(hi)
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                rk4_step(x, u, zero_w, p, mid, stages, work, trial)
                if point_state(trial, p, foot_at, J)[1] >= 0.0:
                    lo = mid
                else:
                    hi = mid
            rk4_step(x, u, zero_w, p, hi, stages, work, trial)
            fx, fz, _, _ = point_state(trial, p, foot_at, J)
            impact(trial, p, x)
            strikes[walked, 0] = t_step + hi
            strikes[walked, 1] = fx
            strikes[walked, 2] = k
            walked += 1
            foot += fx
            t_step = 0.0
            i = 0
            _begin(x, p, start)
            if walked >= steps:        # keep the state just after the last strike too
                controller(x, p, i, start, table, settings, u)
                states[k] = x
                torques[k] = u
                feet[k] = foot
                return k + 1, walked, False
        else:
            x[:] = nxt
            t_step += dt
            i += 1
        absolute_angles(x[:N], phi)
        # written so that a state gone non-finite (a friction too stiff for the step) falls
        if not (hip_at(phi, p)[1] >= HIP_MIN and abs(phi[2]) <= TORSO_MAX) \
                or t_step > MAX_STEP_TIME:
            return k, walked, True
    return k, walked, True


def initial_state(p, gait=GAIT, speed=1.8):
    """Just after a heel strike of a rough guess of the gait, for ``walk`` to start from."""
    # before the strike: stance leg almost straight at +α, swing foot on the ground in front
    knee = -gait[KNEE_PUSH]
    theta = gait[ALPHA]
    q = np.zeros(N)
    q[0] = theta - 0.5 * knee
    q[1] = knee
    q[2] = -(q[0] + q[1])
    lo, hi = -1.0, 0.0
    q[4] = gait[KNEE_STRIKE]
    x = np.zeros(2 * N)
    for _ in range(60):        # swing thigh angle that puts the foot on the ground ahead
        mid = 0.5 * (lo + hi)
        q[3] = mid - q[0] - q[1] - q[2]
        x[:N] = q
        if swing_foot(x, p)[1] > 0.0:
            lo = mid
        else:
            hi = mid
    x[N:] = (speed, 0.0, -speed, 0.0, 0.0)     # stance leg rotating at ``speed`` rad/s
    out = np.empty(2 * N)
    impact(x, p, out)
    return out


def _capacity(steps: int, dt: float) -> int:
    """Samples a walk of ``steps`` steps can need (each lasts MAX_STEP_TIME at most)."""
    return int(steps * MAX_STEP_TIME / dt) + 2


def walk_bytes(steps: int, dt: float) -> int:
    """Bytes of the records ``walk`` allocates: states (10), torques (4), stance foot (1)."""
    return _capacity(steps, dt) * (2 * N + 4 + 1) * 8 + steps * 3 * 8


def walk(p, steps=100, dt=0.001, gait=None, gains=None, friction=None, x0=None,
         policy=None) -> dict:
    """Walk the PD controller, or the local ``policy`` (its table for ``policy_controller``,
    ``policy_table``), for ``steps`` steps (or until it falls).

    ``friction`` (μ1..μ4, paper Table III) replaces the joint friction in ``p``: the
    controller does not know about it.

    Returns the states (relative to each step's stance foot), the torques held from each
    sample to the next, the stance foot's position on the ground for every sample, the
    index of the first sample after each strike (``strike_samples``), per-step durations,
    lengths and control costs (1/N) Σ‖u‖² over the step's N samples, the mean forward
    speed (distance over time) and whether it fell. Samples are ``dt`` apart except the
    last one of each step, which lasts only until the strike.
    """
    gait = GAIT if gait is None else np.asarray(gait, dtype=np.float64)
    gains = GAINS if gains is None else np.asarray(gains, dtype=np.float64)
    if friction is not None:
        p = p.copy()
        p[FRICTION:FRICTION + 4] = friction
    x0 = initial_state(p, gait) if x0 is None else np.ascontiguousarray(x0, dtype=np.float64)
    capacity = _capacity(steps, dt)
    states = np.empty((capacity, 2 * N))
    torques = np.empty((capacity, 4))
    feet = np.empty(capacity)
    strikes = np.zeros((steps, 3))
    if policy is None:
        controller, table, settings = pd_controller, np.zeros((1, 1)), np.concatenate([gait, gains])
    else:
        table = np.ascontiguousarray(policy, dtype=np.float64)
        controller, settings = policy_controller, np.zeros(1)
    k, walked, fell = _walk(x0, np.ascontiguousarray(p, dtype=np.float64), controller, table,
                            settings, float(dt), int(steps), states, torques, feet, strikes)
    strikes = strikes[:walked]
    bounds = np.concatenate([[0], strikes[:, 2].astype(np.int64)])
    cost = np.array([np.mean(np.sum(torques[a:b] ** 2, axis=1))
                     for a, b in zip(bounds[:-1], bounds[1:])])
    durations = strikes[:, 0]
    distance = strikes[:, 1].sum()
    return {"states": states[:k], "torques": torques[:k], "stance_foot": feet[:k],
            "step_durations": durations, "step_lengths": strikes[:, 1],
            "strike_samples": bounds[1:], "step_costs": cost, "steps": walked, "fell": fell,
            "speed": distance / durations.sum() if walked else 0.0}


def policy_table(u, gains, x) -> np.ndarray:
    """The rows ``policy_controller`` reads: (u_i, K_i row-major, x_i) for i < N."""
    steps = len(u)
    return np.ascontiguousarray(np.hstack([u, gains.reshape(steps, -1), x[:steps]]))
