"""The planar bipedal spring-mass model (thesis Ch. 3, eq. 3.1): dynamics, events, simulation.

A point mass m at (x, z) on two massless legs of rest length l0. A stance leg with its
foot at ``foot`` pushes along the leg with

    F = k (l0 − l) + b (l0 − l) l̇,      l = |(x − foot, z)|          (Sec. 3.5; b = 0: eq. 3.1)

so ẍ = Σ F Δx / (m l), z̈ = Σ F z / (m l) − g with Δx = x − foot. The damping term's power is
b (l0 − l) l̇², so b < 0 dissipates and b > 0 injects energy, as the thesis writes it.

The phase is the number of stance legs: FLIGHT 0, SINGLE 1, DOUBLE 2. The Cartesian state is
s = (x, z, ẋ, ż); the contact vector c = (n, foot_0, foot_1, k_0, k_1) holds the stance legs
in the order they touched down (slot 0 the older one) and their stiffnesses, so one
``dynamics(s, c, p, ds)`` of the shared ``core.integration.rk4`` signature covers every phase.

Events (Sec. 3.1): takeoff of stance leg i when Δx_i² + z² − l0² crosses zero upwards (the
leg extends back to l0), touchdown of the swing leg when l0 sin α − z crosses zero upwards
(the mass falls to the height of a leg held at landing angle α from the ground, its foot
at x + l0 cos α), and the apex of the mass when ż crosses zero downwards. An event is
located by bisection of the RK4 step length to ``EVENT_TOLERANCE_S``.
"""

import numpy as np
from numba import njit

from core.integration import rk4

FALLEN, FLIGHT, SINGLE, DOUBLE = -1, 0, 1, 2
# packed parameter layout
MASS, LEG, GRAVITY, DAMPING = range(4)
# the control vector: stiffness per stance slot (a landing leg takes the next free slot)
STIFF_0, STIFF_1, LANDING_ANGLE, PLACE_TIME = range(4)
TOUCHDOWN, APEX = 2, 3  # event codes; takeoffs are the slot numbers 0 and 1
EVENT_TOLERANCE_S = 1e-8
MAX_EVENTS = 4
DEFAULT_DT, DEFAULT_SUBSTEPS = 0.010, 10  # the thesis's horizon (Sec. 3.5.1), 1 ms RK4 steps


@njit(cache=True, inline="always", error_model="numpy")
def leg_force(dx, z, vx, vz, k, p):
    """Force along a stance leg (positive pushes the mass away from the foot); Δx = x − foot."""
    length = np.sqrt(dx * dx + z * z)
    rate = (dx * vx + z * vz) / length
    compression = p[LEG] - length
    return k * compression + p[DAMPING] * compression * rate


@njit(cache=True, inline="always", error_model="numpy")
def dynamics(s, c, p, ds):
    """ds/dt of s = (x, z, ẋ, ż) with the stance legs of contact vector ``c`` (5,)."""
    ax = 0.0
    az = -p[GRAVITY]
    for i in range(int(c[0])):
        dx = s[0] - c[1 + i]
        length = np.sqrt(dx * dx + s[1] * s[1])
        f = leg_force(dx, s[1], s[2], s[3], c[3 + i], p) / (p[MASS] * length)
        ax += f * dx
        az += f * s[1]
    ds[0] = s[2]
    ds[1] = s[3]
    ds[2] = ax
    ds[3] = az


@njit(cache=True, inline="always", error_model="numpy")
def event_value(event, s, c, alpha, p):
    """The event function: takeoff of slot ``event`` (0, 1), TOUCHDOWN or APEX; fires at ≥ 0."""
    if event == TOUCHDOWN:
        return p[LEG] * np.sin(alpha) - s[1]
    if event == APEX:  # the mass stops rising
        return -s[3]
    dx = s[0] - c[1 + event]
    return dx * dx + s[1] * s[1] - p[LEG] * p[LEG]


@njit(cache=True, inline="always", error_model="numpy")
def rk4_step(s, c, p, h, work, out):
    rk4(dynamics, s, c, p, h, 1, work[0], work[1], work[2], work[3], work[4], out)


@njit(cache=True, error_model="numpy")
def locate_event(event, s, c, alpha, p, h, work, probe):
    """Step length in (0, h] at which ``event`` fires, to EVENT_TOLERANCE_S (its upper end)."""
    lo, hi = 0.0, h
    while hi - lo > EVENT_TOLERANCE_S:
        mid = 0.5 * (lo + hi)
        rk4_step(s, c, p, mid, work, probe)
        if event_value(event, probe, c, alpha, p) >= 0.0:
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True, error_model="numpy")
def take_off(c, slot):
    if slot == 0:
        c[1] = c[2]
        c[3] = c[4]
    c[0] -= 1.0


@njit(cache=True, error_model="numpy")
def touch_down(c, foot, k):
    n = int(c[0])
    c[1 + n] = foot
    c[3 + n] = k
    c[0] += 1.0
