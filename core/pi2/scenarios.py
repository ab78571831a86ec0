"""The learning scenarios of Anjidani et al. 2017 (Table 2, Sec. 7.1) and the gaits of Table 3.

A scenario fixes the environment (ground slope, force on the torso top, the friction of the
test phase), the desired speed, the initial noise level ρ_init, the Bezier degree and the
torque and friction targets of the cost. A gait of Table 3 is a scenario learned with or
without one of the controller-model errors of Table A.2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Θ of eq. (A.1), one row per joint (q1..q4), Bezier degree 3
INITIAL_THETA = np.array([[3.47, 3.294, 3.399, 2.947],
                          [2.934, 3.606, 3.62, 3.445],
                          [0.1962, 0.1712, 0.153, 0.115],
                          [0.1258, 1.147, 0.3627, 0.2013]])
# x0 of Appendix A
INITIAL_STATE = np.array([3.2741, 3.4364, 0.1701, 0.6643, -0.012,
                          -1.5344, 2.0201, -0.2029, 0.0244, 0.0])
# Appendix A writes z₂ = −3.556 (Sec. 3: −3.3556) and z₁ = −2.9835. In these coordinates z
# grows along a step, and x0 lies on the constraint surface of eq. (A.1) only with
# s = (z + 3.556)/(−2.9835 + 3.556): z⁺ = −3.556 starts the step, z⁻ = −2.9835 ends it.
Z_PLUS, Z_MINUS = -3.556, -2.9835
NOISE_SHARES = np.array([2.0, 3.0, 1.0, 5.0])   # σ_d² = share_d ρ (Sec. 7.1)

# Table A.2: relative errors of (M, I, l, p^M) of torso, femur and tibia in the controller's model
MODEL_ERRORS = {
    "ME1": {"torso": (0.4, 0.4, 0.01, -0.1), "femur": (-0.4, 0.4, 0.01, 0.1),
            "tibia": (-0.4, 0.4, 0.01, -0.1)},
    "ME2": {"torso": (0.4, -0.4, 0.01, -0.1), "femur": (0.4, -0.4, 0.01, 0.1),
            "tibia": (-0.4, -0.4, 0.01, -0.1)},
    "ME3": {"torso": (-0.4, 0.4, -0.01, 0.1), "femur": (-0.4, 0.4, -0.01, 0.1),
            "tibia": (0.4, -0.4, 0.01, 0.1)},
}


@dataclass(frozen=True)
class Scenario:
    rho_init: float
    v_des: float
    slope_deg: float = 0.0
    force: tuple[float, float] = (0.0, 0.0)
    degree: int = 3              # Bezier degree L (L + 1 coefficients per joint)
    peak_torque: float = 140.0   # pick_des of r_torque
    mu_des: float = 0.5          # μ_des of r_stance and r_impact¹
    test_friction: float = 0.6   # the ground's static friction in the test phase


SCENARIOS = {
    "flat": Scenario(rho_init=0.002, v_des=0.8, degree=6, peak_torque=60.0),
    "force_-30_-100": Scenario(rho_init=0.02, v_des=0.8, force=(-30.0, -100.0)),
    "force_40_-100": Scenario(rho_init=0.005, v_des=1.4, force=(40.0, -100.0)),
    "slope_-18": Scenario(rho_init=0.02, v_des=0.8, slope_deg=-18.0, mu_des=0.7, test_friction=0.7),
    "slope_18": Scenario(rho_init=0.005, v_des=0.5, slope_deg=18.0, mu_des=0.7, test_friction=0.7),
}

# Table 3's gaits: (scenario, model error or None)
GAITS = {
    "G1": ("flat", None), "G2": ("flat", "ME1"),
    "G3": ("force_-30_-100", None), "G4": ("force_-30_-100", "ME2"),
    "G5": ("force_40_-100", None), "G6": ("force_40_-100", "ME2"),
    "G7": ("slope_-18", None), "G8": ("slope_-18", "ME3"),
    "G9": ("slope_18", None), "G10": ("slope_18", "ME3"),
}


def scenario(name: str) -> Scenario:
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; known: {sorted(SCENARIOS)}")
    return SCENARIOS[name]


def model_error(name: str | None) -> dict | None:
    if name is None:
        return None
    if name not in MODEL_ERRORS:
        raise ValueError(f"unknown model error {name!r}; known: {sorted(MODEL_ERRORS)}")
    return MODEL_ERRORS[name]


def gait_of(scenario_name: str, error: str | None) -> str | None:
    """The Table 3 name of a (scenario, model error) pair, if it is one."""
    for name, pair in GAITS.items():
        if pair == (scenario_name, error):
            return name
    return None
