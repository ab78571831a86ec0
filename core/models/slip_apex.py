"""The spring-mass running model on its apex Poincaré section (thesis Sec. 3.4.2, Fig. 3.4; Ch. 5).

A point mass m on a massless spring leg of rest length l0 and stiffness k.
From a flight apex at height y (the horizontal speed follows from the
conserved energy), the leg lands at angle α measured from the ground
(touchdown event l0·sin α − z = 0), the stance phase runs until the leg is
back at l0 (takeoff event |r| − l0 = 0, located to 1e-9 s by bisection of
the last RK4 step), and the next apex height is where the ballistic flight
peaks. Stance uses the shared RK4 of ``core.integration``; its one-leg
right-hand side is written out here because the bipedal model's general one
(``core.models.smm``), looping over its stance legs, made the Fig. 3.4 solve 3.5×
slower. One ``step`` is one such stride: state (y,), action (α,), and the
step cost is the squared miss of the target apex height, (y' − y*)².

A stride that cannot happen — an apex below the touchdown height, a mass
that reaches the ground, a leg that never extends again, a takeoff moving
down or backwards — arrives at NaN, which the solvers treat as leaving the
grid.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from core.integration import rk4
from core.models.base import STEP_SIGNATURE, ModelInstance

# packed parameter layout
MASS, LEG, STIFFNESS, GRAVITY, ENERGY, TARGET, STANCE_STEP, MAX_STANCE = range(8)
EVENT_TOLERANCE_S = 1e-9


@njit(cache=True, error_model="numpy")
def _stance_rhs(s, u, p, out):
    """s = (x, z, ẋ, ż) relative to the foot; writes ds/dt (the leg takes no action u)."""
    length = np.sqrt(s[0] * s[0] + s[1] * s[1])
    force = p[STIFFNESS] * (p[LEG] - length) / (p[MASS] * length)
    out[0] = s[2]
    out[1] = s[3]
    out[2] = force * s[0]
    out[3] = force * s[1] - p[GRAVITY]


@njit(cache=True, error_model="numpy")
def _step(s, p, h, work, out):
    rk4(_stance_rhs, s, work[5], p, h, 1, work[0], work[1], work[2], work[3], work[4], out)


@njit(cache=True, error_model="numpy")
def stance(x, z, vx, vz, p, out):
    """Integrate stance from touchdown (mass at (x, z) relative to the foot) to takeoff.

    Writes the takeoff state (x, z, ẋ, ż) into ``out`` and returns the stance
    time, or −1 when the mass reaches the ground or the leg does not extend
    back to l0 within the time limit.
    """
    s = np.array([x, z, vx, vz])
    work = np.empty((7, 4))
    nxt = work[6]
    h = p[STANCE_STEP]
    t = 0.0
    compressed = False
    while t < p[MAX_STANCE]:
        _step(s, p, h, work, nxt)
        length = np.sqrt(nxt[0] * nxt[0] + nxt[1] * nxt[1])
        if nxt[1] <= 0.0:
            return -1.0
        if length < p[LEG]:
            compressed = True
        elif compressed:
            # the takeoff lies inside this step: bisect its length
            lo, hi = 0.0, h
            while hi - lo > EVENT_TOLERANCE_S:
                mid = 0.5 * (lo + hi)
                _step(s, p, mid, work, nxt)
                if np.sqrt(nxt[0] * nxt[0] + nxt[1] * nxt[1]) < p[LEG]:
                    lo = mid
                else:
                    hi = mid
            _step(s, p, hi, work, out)
            return t + hi
        for i in range(4):
            s[i] = nxt[i]
        t += h
    return -1.0


@njit(cache=True, error_model="numpy")
def apex_return(y, alpha, p):
    """Next apex height after landing at angle ``alpha`` (rad) from an apex at height ``y``."""
    g, m = p[GRAVITY], p[MASS]
    kinetic = p[ENERGY] - m * g * y
    touchdown_z = p[LEG] * np.sin(alpha)
    if kinetic <= 0.0 or not (0.0 < alpha < 0.5 * np.pi) or y <= touchdown_z:
        return np.nan
    vx = np.sqrt(2.0 * kinetic / m)
    vz = -np.sqrt(2.0 * g * (y - touchdown_z))
    takeoff = np.empty(4)
    if stance(-p[LEG] * np.cos(alpha), touchdown_z, vx, vz, p, takeoff) < 0.0:
        return np.nan
    if takeoff[2] <= 0.0 or takeoff[3] <= 0.0:
        return np.nan
    return takeoff[1] + takeoff[3] * takeoff[3] / (2.0 * g)


@njit(STEP_SIGNATURE, cache=True, error_model="numpy")
def step(x, u, p, dt, substeps, work, out):
    out[0] = apex_return(x[0], u[0], p)
    miss = out[0] - p[TARGET]
    return miss * miss


def build(speed: float, apex_height: float, mass: float, leg_length: float, stiffness: float,
          gravity: float = 9.81, stance_step: float = 1e-4, max_stance_s: float = 2.0) -> ModelInstance:
    """The model whose energy is that of running at ``speed`` with apex ``apex_height``."""
    for name, value in (("speed", speed), ("apex_height", apex_height), ("mass", mass),
                        ("leg_length", leg_length), ("stiffness", stiffness)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"'{name}' must be positive")
    if apex_height <= leg_length * 0.05:
        raise ValueError("'apex_height' is too low for a running gait")
    energy = mass * gravity * apex_height + 0.5 * mass * speed ** 2
    params = np.array([mass, leg_length, stiffness, gravity, energy, apex_height, stance_step,
                       max_stance_s], dtype=np.float64)
    return ModelInstance(
        name="slip_apex", state_dim=1, action_dim=1, params=params,
        dynamics=None, running_cost=None, step=step,
        state_names=("apex_height",), state_units=("m",),
        action_names=("landing_angle",), action_units=("rad",), periodic=(False,),
        values={"speed": speed, "apex_height": apex_height, "mass": mass,
                "leg_length": leg_length, "stiffness": stiffness, "gravity": gravity})
