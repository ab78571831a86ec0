"""Grid encodings of the biped spring-mass model's phases (thesis Sec. 3.2, Table 3.1).

Each encoding is free of duplicate and infeasible states, as the thesis asks:

    FLIGHT  (3,): (z, ẋ, ż)                 x does not matter
    SINGLE  (4,): (α, l, ẋ, ż)              stance leg angle from the ground, α ∈ (0, π)
                                             (foot at x + l cos α: α < π/2 is ahead), length l
    DOUBLE  (5,): (l_lead, l_trail, d, ẋ, ż) leg lengths of the leading and trailing feet and
                                             the step length d = foot_lead − foot_trail > 0

Storing leg lengths rather than foot offsets bounds them by l0 directly (Sec. 3.2.3), and
(l_lead, l_trail, d) is a triangle that fixes the mass above the ground uniquely when it obeys
the strict triangle inequality (Sec. 3.2.5). Decoding puts the mass at x = 0; the Cartesian
state is (x, z, ẋ, ż) with the stance feet's x in ``feet`` (2,), trailing first in DOUBLE.
"""

import numpy as np
from numba import njit

from core.models.smm.dynamics import FLIGHT, LEG, SINGLE

ENCODING_DIM = (3, 4, 5)


@njit(cache=True, error_model="numpy")
def feasible(phase, e, p):
    """Whether encoding ``e`` of ``phase`` is a state the model can be in."""
    if phase == FLIGHT:
        return e[0] > 0.0
    if phase == SINGLE:
        return 0.0 < e[0] < np.pi and 0.0 < e[1] <= p[LEG]
    lead, trail, d = e[0], e[1], e[2]
    return (0.0 < lead <= p[LEG] and 0.0 < trail <= p[LEG] and d > 0.0
            and lead + trail > d and lead + d > trail and trail + d > lead)


@njit(cache=True, error_model="numpy")
def decode(phase, e, p, s, feet):
    """Encoding → Cartesian state ``s`` (4,) and stance ``feet`` (2,); False (NaN) if infeasible."""
    feet[:] = np.nan
    if not feasible(phase, e, p):
        s[:] = np.nan
        return False
    n = phase + 1  # the velocities follow the position coordinates
    s[0] = 0.0
    s[2], s[3] = e[n], e[n + 1]
    if phase == FLIGHT:
        s[1] = e[0]
    elif phase == SINGLE:
        s[1] = e[1] * np.sin(e[0])
        feet[0] = e[1] * np.cos(e[0])
    else:
        lead, trail, d = e[0], e[1], e[2]
        along = (trail * trail - lead * lead + d * d) / (2.0 * d)  # mass x from the trailing foot
        s[1] = np.sqrt(trail * trail - along * along)
        feet[0], feet[1] = -along, d - along
    return True


@njit(cache=True, error_model="numpy")
def encode(phase, s, feet, e):
    """Cartesian state ``s`` (4,) with stance ``feet`` (2,) → encoding ``e`` of ``phase``."""
    n = phase + 1
    e[n], e[n + 1] = s[2], s[3]
    if phase == FLIGHT:
        e[0] = s[1]
    elif phase == SINGLE:
        ahead = feet[0] - s[0]
        e[0] = np.arctan2(s[1], ahead)
        e[1] = np.sqrt(ahead * ahead + s[1] * s[1])
    else:
        trail, lead = min(feet[0], feet[1]), max(feet[0], feet[1])
        e[0] = np.sqrt((lead - s[0]) ** 2 + s[1] * s[1])
        e[1] = np.sqrt((trail - s[0]) ** 2 + s[1] * s[1])
        e[2] = lead - trail
