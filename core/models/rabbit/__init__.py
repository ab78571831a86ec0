"""RABBIT, the planar five-link point-foot biped with torso (Anjidani et al. 2017, Appendix A).

Table A.1's parameters (``params``), the stance-phase dynamics of eq. (3.1) with joint friction,
an external force on the torso top and the ground slope, the stance-foot contact force
(``dynamics``), the impact map Δ with the exchange of legs (``impact``) and the same model in
MJCF for MuJoCo (``mjcf``). Not registered in ``core.models.MODELS``: its hybrid steps are
driven by the HZD controller, not by the grid DP.
"""

from core.models.rabbit.params import params
from core.models.rabbit.dynamics import (accelerations, angular_momentum, bias, com,
                                         contact_force, continuous, energy,
                                         extended_mass_matrix, hip, mass_matrix, step,
                                         swing_foot, swing_foot_height, torso_top)
from core.models.rabbit.impact import impact, impact_extended, relabel
from core.models.rabbit.mjcf import QPOS_FROM_Q, mjcf

__all__ = ["QPOS_FROM_Q", "accelerations", "angular_momentum", "bias", "com", "contact_force",
           "continuous", "energy", "extended_mass_matrix", "hip", "impact", "impact_extended",
           "mass_matrix", "mjcf", "params", "relabel", "step", "swing_foot",
           "swing_foot_height", "torso_top"]
