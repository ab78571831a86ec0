"""Per-event costs of the discrete gait-event DP (thesis eq. 3.13–3.16), discounted.

An interval from one gait event to the next, of duration T, costs c and discounts the rest,

    v(s) = c + e^(−μ_t T) v(s')

with, from the interval's figures (``core.models.smm.event_map`` stats) and the speed ẋ' at
its end:

    time      c = 1 − e^(−μ_t T)                     (the Kruzkov minimum-time backup, eq. 3.7)
    impulse   c = μ_i (F̄_A t_A + F̄_B t_B)² + μ_ẋ (ẋ_d − ẋ')²                  (eq. 3.13)
    legforce  c = μ_i (F̄_A + F̄_B)² + μ_ẋ (ẋ_d − ẋ')²                        (eq. 3.14)
    work      c = (∫max(F_A l̇_A, 0) dt + ∫max(F_B l̇_B, 0) dt) / (m g max(d, d_min)) (eq. 3.15)

F̄ is a leg's mean force over its stance time t in the interval, d the forward distance. With
μ_c > 0 the three event costs are divided by μ_c·t_contact (eq. 3.16), t_contact the stance
time of both legs, so that longer contacts are preferred over fast switching; an interval
without contact (a flight from its apex to touchdown) then costs nothing beyond its discount.

``w`` is the packed weight vector (KIND, MU_T, MU_IMPULSE, MU_XDOT, XDOT_DESIRED, MU_CONTACT,
MIN_DISTANCE).
"""

import numpy as np
from numba import njit

from core.models.smm.dynamics import GRAVITY, MASS
from core.models.smm.event_map import CONTACT_A, CONTACT_B, DISTANCE, ELAPSED, IMPULSE_A, IMPULSE_B, WORK

TIME, IMPULSE, LEGFORCE, WORK_DONE = 0, 1, 2, 3
KINDS = {"time": TIME, "impulse": IMPULSE, "legforce": LEGFORCE, "work": WORK_DONE}
KIND, MU_T, MU_IMPULSE, MU_XDOT, XDOT_DESIRED, MU_CONTACT, MIN_DISTANCE = range(7)


def weights(kind: str = "time", mu_t: float = 1.0, mu_impulse: float = 0.0,
            mu_xdot: float = 0.0, xdot_desired: float = 0.0, mu_contact: float = 0.0,
            min_distance: float = 0.05) -> np.ndarray:
    """The packed weights; raises ValueError for an unknown kind or bad weights."""
    if kind not in KINDS:
        raise ValueError(f"unknown event cost '{kind}'; known: {sorted(KINDS)}")
    if not (np.isfinite(mu_t) and mu_t > 0):
        raise ValueError("'mu_t' must be positive")
    values = (mu_impulse, mu_xdot, mu_contact)
    if not all(np.isfinite(v) and v >= 0 for v in values) or not np.isfinite(xdot_desired):
        raise ValueError("event cost weights must be finite and non-negative")
    if not (np.isfinite(min_distance) and min_distance > 0):
        raise ValueError("'min_distance' must be positive")
    return np.array([KINDS[kind], mu_t, mu_impulse, mu_xdot, xdot_desired, mu_contact,
                     min_distance], dtype=np.float64)


@njit(cache=True, error_model="numpy")
def _mean_force(stats, leg):
    t = stats[CONTACT_A + leg]
    return stats[IMPULSE_A + leg] / t if t > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def event_cost(stats, x_dot_end, p, w):
    """(cost, discount) of one interval."""
    decay = np.exp(-w[MU_T] * stats[ELAPSED])
    kind = int(w[KIND])
    if kind == TIME:
        return 1.0 - decay, decay
    contact = stats[CONTACT_A] + stats[CONTACT_B]
    if contact <= 0.0 and w[MU_CONTACT] > 0.0:
        return 0.0, decay
    speed = w[MU_XDOT] * (w[XDOT_DESIRED] - x_dot_end) ** 2
    if kind == IMPULSE:
        cost = w[MU_IMPULSE] * (stats[IMPULSE_A] + stats[IMPULSE_B]) ** 2 + speed
    elif kind == LEGFORCE:
        cost = w[MU_IMPULSE] * (_mean_force(stats, 0) + _mean_force(stats, 1)) ** 2 + speed
    else:
        weight = p[MASS] * p[GRAVITY]
        cost = stats[WORK] / (weight * max(stats[DISTANCE], w[MIN_DISTANCE]))
    if w[MU_CONTACT] > 0.0:
        cost /= w[MU_CONTACT] * contact
    return cost, decay


__all__ = ["IMPULSE", "KINDS", "LEGFORCE", "TIME", "WORK_DONE", "event_cost", "weights"]
