"""RABBIT's parameters (Anjidani et al. 2017, Table A.1 and Appendix A) as a packed float64 vector.

Both legs are the same, so every link property is stored once for the torso, the femur and the
tibia (``TORSO``, ``FEMUR``, ``TIBIA``). ``COM + k`` is the distance of link k's centre of mass
from its upper joint: the hip for torso and femur, the knee for the tibia. The joint friction
F_fr = F_v q̇ + F_s sgn(q̇) acts on the four actuated joints in the order of q (stance hip, swing
hip, stance knee, swing knee); the paper's fifth diagonal entry, on the torso angle, is zero.
``SLOPE`` is the ground's inclination in radians (positive: uphill in +x, the walking direction)
and ``FORCE`` the constant external force (F_x, F_z) on the top of the torso. After them come
constants of the link geometry that the dynamics kernels would otherwise recompute on every
call (``dynamics.derive``); ``params`` fills them, so build parameter vectors with it.

The paper gives no rotor inertias or gear ratios, so the model has none.
"""

import numpy as np

TORSO, FEMUR, TIBIA = 0, 1, 2
MASS, INERTIA, LENGTH, COM = 0, 3, 6, 9
GRAVITY = 12
VISCOUS = 13          # F_v of q1..q4
COULOMB = 17          # F_s of q1..q4
SLOPE = 21
FORCE = 22            # F_x, F_z at the top of the torso
RAW_SIZE = 24
LINK_A = 24           # derived: the link levers A (5×5, row-major; ``dynamics.link_levers``)
COUPLING = 49         # derived: Cm[j, k] = Σ_i m_i A[i, j] A[i, k] (5×5)
WEIGHT = 74           # derived: Σ_i m_i A[i, k], gravity's lever on θ_k (5)
TOP_LEVER = 79        # derived: the torso top's lever (5)
SIZE = 84

DEFAULTS = {
    "masses": (12.0, 6.8, 3.2),           # M_T, M_f, M_t (kg)
    "inertias": (1.33, 0.47, 0.2),        # I_T, I_f, I_t (kg m²) about each centre of mass
    "lengths": (0.63, 0.4, 0.4),          # l_T, l_f, l_t (m)
    "coms": (0.24, 0.11, 0.24),           # p_T^M, p_f^M, p_t^M (m)
    "gravity": 9.81,
    "viscous": (16.5, 16.5, 5.48, 5.48),  # F_v (N m s)
    "coulomb": (15.0, 15.0, 8.84, 8.84),  # F_s (N m)
    "slope": 0.0,
    "external_force": (0.0, 0.0),         # (F_x, F_z) in N
}
_SIZES = {"masses": 3, "inertias": 3, "lengths": 3, "coms": 3, "gravity": 1, "viscous": 4,
          "coulomb": 4, "slope": 1, "external_force": 2}


def params(**overrides) -> np.ndarray:
    """The packed parameter vector (SIZE,): Table A.1 with any of ``DEFAULTS`` replaced (the
    first RAW_SIZE numbers), then the derived constants."""
    unknown = sorted(set(overrides) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"unknown RABBIT parameter(s) {unknown}; known: {sorted(DEFAULTS)}")
    values = {}
    for name, default in DEFAULTS.items():
        value = np.atleast_1d(np.asarray(overrides.get(name, default), dtype=np.float64))
        if value.shape != (_SIZES[name],):
            raise ValueError(f"'{name}' needs {_SIZES[name]} value(s), got shape {value.shape}")
        if not np.all(np.isfinite(value)):
            raise ValueError(f"'{name}' must be finite")
        values[name] = value
    for name in ("masses", "inertias", "lengths", "gravity"):
        if np.any(values[name] <= 0):
            raise ValueError(f"'{name}' must be positive")
    if np.any(values["coms"] < 0) or np.any(values["coms"] > values["lengths"]):
        raise ValueError("'coms' must lie on their links (0 <= com <= length)")
    for name in ("viscous", "coulomb"):
        if np.any(values[name] < 0):
            raise ValueError(f"'{name}' friction must be >= 0")
    if not abs(values["slope"][0]) < np.pi / 2:
        raise ValueError("'slope' must lie strictly between -pi/2 and pi/2 radians")
    p = np.concatenate([values[name] for name in DEFAULTS] + [np.zeros(SIZE - RAW_SIZE)])
    assert p.shape == (SIZE,)
    from core.models.rabbit.dynamics import derive   # dynamics imports this module
    derive(p)
    return p
