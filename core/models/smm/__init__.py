"""The planar bipedal spring-mass model (thesis Ch. 3): phases, events and their encodings.

Not registered in ``core.models.MODELS`` yet: its phases need a multi-phase DP to plug into.
"""

import numpy as np

from core.models.smm.dynamics import (DAMPING, DEFAULT_DT, DEFAULT_SUBSTEPS, DOUBLE,
                                      EVENT_TOLERANCE_S, FALLEN, FLIGHT, GRAVITY,
                                      LANDING_ANGLE, LEG, MASS, MAX_EVENTS, PLACE_TIME, SINGLE,
                                      STIFF_0, STIFF_1, TOUCHDOWN, dynamics, event_value,
                                      leg_force)
from core.models.smm.simulation import advance, simulate
from core.models.smm.encoding import ENCODING_DIM, decode, encode, feasible


def params(mass: float = 80.0, leg_length: float = 1.0, gravity: float = 9.81,
           damping: float = 0.0) -> np.ndarray:
    """The packed parameter vector (4,); damping b in N·s/m² (see ``dynamics``)."""
    for name, value in (("mass", mass), ("leg_length", leg_length), ("gravity", gravity)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"'{name}' must be positive")
    if not np.isfinite(damping):
        raise ValueError("'damping' must be finite")
    return np.array([mass, leg_length, gravity, damping], dtype=np.float64)


__all__ = ["advance", "DAMPING", "DEFAULT_DT", "DEFAULT_SUBSTEPS", "DOUBLE", "ENCODING_DIM",
           "EVENT_TOLERANCE_S", "FALLEN", "FLIGHT", "GRAVITY", "LANDING_ANGLE", "LEG", "MASS",
           "MAX_EVENTS", "PLACE_TIME", "SINGLE", "STIFF_0", "STIFF_1", "TOUCHDOWN", "decode",
           "dynamics", "encode", "event_value", "feasible", "leg_force", "params", "simulate"]
