"""Running costs of the continuous-time biped DP (thesis eq. 3.10–3.12), discounted.

Every cost is written as the discounted integral over a step of length Δt,

    v(s) = ∫₀^Δt e^(−μ_t t) c(t) dt + e^(−μ_t Δt) v(s')

so the minimum-time cost c = μ_t gives the Kruzkov backup 1 − e^(−μ_t Δt)(1 − v(s'))
of eq. 3.7/3.10 exactly (it is evaluated in closed form), and the force (3.11) and positive
power (3.12) costs are their squared rates with the desired-speed term:

    force:  (μ_F (F₁ + F₂))² + (μ_ẋ (ẋ_d − ẋ))²
    power:  (μ_P (max(F₁ l̇₁, 0) + max(F₂ l̇₂, 0)))² + (μ_ẋ (ẋ_d − ẋ))²

``w`` is the packed weight vector (KIND, MU_T, MU_F, MU_XDOT, MU_POWER, XDOT_DESIRED).
"""

import numpy as np
from numba import njit

from core.models.smm.dynamics import leg_force

TIME, FORCE, POWER = 0, 1, 2
KINDS = {"time": TIME, "force": FORCE, "power": POWER}
KIND, MU_T, MU_F, MU_XDOT, MU_POWER, XDOT_DESIRED = range(6)


def weights(kind: str = "time", mu_t: float = 1.0, mu_force: float = 0.0,
            mu_xdot: float = 0.0, mu_power: float = 0.0, xdot_desired: float = 0.0) -> np.ndarray:
    """The packed weights; raises ValueError for an unknown kind or a non-positive μ_t."""
    if kind not in KINDS:
        raise ValueError(f"unknown cost '{kind}'; known: {sorted(KINDS)}")
    if not (np.isfinite(mu_t) and mu_t > 0):
        raise ValueError("'mu_t' must be positive")
    values = (mu_force, mu_xdot, mu_power, xdot_desired)
    if not all(np.isfinite(v) for v in values) or min(values[:3]) < 0:
        raise ValueError("cost weights must be finite and non-negative")
    return np.array([KINDS[kind], mu_t, *values], dtype=np.float64)


@njit(cache=True, error_model="numpy")
def rate(s, c, p, w):
    """The undiscounted cost rate c(t) of state ``s`` with the stance legs of ``c``."""
    kind = int(w[KIND])
    if kind == TIME:
        return w[MU_T]
    push = 0.0
    for i in range(int(c[0])):
        dx = s[0] - c[1 + i]
        force = leg_force(dx, s[1], s[2], s[3], c[3 + i], p)
        if kind == FORCE:
            push += force
        else:
            extension = (dx * s[2] + s[1] * s[3]) / np.sqrt(dx * dx + s[1] * s[1])
            push += max(force * extension, 0.0)
    scale = w[MU_F] if kind == FORCE else w[MU_POWER]
    speed = w[MU_XDOT] * (w[XDOT_DESIRED] - s[2])
    return (scale * push) ** 2 + speed * speed


@njit(cache=True, error_model="numpy")
def time_cost(elapsed, w):
    """The closed-form discounted minimum-time cost of ``elapsed`` seconds."""
    return 1.0 - np.exp(-w[MU_T] * elapsed)


__all__ = ["FORCE", "KINDS", "POWER", "TIME", "rate", "time_cost", "weights"]
