"""The five-link planar biped of Morimoto, Zeglin & Atkeson (2003), Table I.

Single-support dynamics with the stance foot pinned (``dynamics``) and their analytic
Jacobian (``jacobian``), the heel-strike impact
with the exchange of legs (``impact``), the same model in MJCF for MuJoCo (``mjcf``) and the
hand-tuned PD walking controller that gives the nominal gait (``walker``). Not registered in
``core.models.MODELS``: its hybrid steps need a trajectory optimiser, not the grid DP.
"""

from core.models.five_link.params import params
from core.models.five_link.dynamics import (accelerations, com, com_velocity, energy, hip,
                                            mass_matrix, step, swing_foot)
from core.models.five_link.impact import impact, relabel
from core.models.five_link.jacobian import jacobian
from core.models.five_link.mjcf import mjcf
from core.models.five_link.walker import walk, walk_bytes

__all__ = ["accelerations", "com", "com_velocity", "energy", "hip",
           "impact", "jacobian", "mass_matrix", "mjcf", "params", "relabel", "step",
           "swing_foot", "walk", "walk_bytes"]
