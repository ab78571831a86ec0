"""Hip-suspended pendulum (Stilman et al. 2005, Sec. II.C).

The biped's leg with the knee locked swings from a fixed hip. State
(θ, θ̇): θ is the hip angle from hanging straight down. Action: hip torque u.

    I θ̈ = u − m g l sin θ − b θ̇
    E(θ, θ̇) = ½ I θ̇² − m g l cos θ                      (eq. 4)
    C = α (E − E_des)² + u²                               (eq. 5)

Defaults are the leg of the paper's Table I (thigh 0.64 kg / 0.2 m, shin
0.22 kg / 0.22 m as uniform rods): m = 0.86 kg, COM 0.154 m below the hip,
I = 0.0306 kg·m² about the hip; the hip torque limit ±1.8 N·m belongs in the
job's action bounds. E_des defaults to the energy of a 60° swing.
"""

import numpy as np
from numba import njit

from core.integration import integrate
from core.models.base import (COST_SIGNATURE, DYNAMICS_SIGNATURE, STEP_SIGNATURE, Model,
                               ModelInstance, Param)

# packed parameter layout
MASS, COM, INERTIA, GRAVITY, DAMPING, ALPHA, E_DES = range(7)


@njit(DYNAMICS_SIGNATURE, cache=True, error_model="numpy")
def dynamics(x, u, p, dx):
    dx[0] = x[1]
    dx[1] = (u[0] - p[MASS] * p[GRAVITY] * p[COM] * np.sin(x[0]) - p[DAMPING] * x[1]) / p[INERTIA]


@njit(cache=True, error_model="numpy")
def energy(theta, omega, p):
    """E(θ, θ̇) of eq. 4; works on scalars and on NumPy arrays alike."""
    return 0.5 * p[INERTIA] * omega * omega - p[MASS] * p[GRAVITY] * p[COM] * np.cos(theta)


@njit(COST_SIGNATURE, cache=True, error_model="numpy")
def running_cost(x, u, p):
    e = energy(x[0], x[1], p) - p[E_DES]
    return p[ALPHA] * e * e + u[0] * u[0]


@njit(STEP_SIGNATURE, cache=True, error_model="numpy")
def step(x, u, p, dt, substeps, work, out):
    return integrate(dynamics, running_cost, x, u, p, dt, substeps, work, out)


_DEFAULT_MGL = 0.86 * 9.81 * 0.154


def _build(v: dict) -> ModelInstance:
    for key in ("mass", "com_length", "inertia", "gravity"):
        if v[key] <= 0:
            raise ValueError(f"pendulum parameter '{key}' must be positive")
    if v["damping"] < 0 or v["alpha"] < 0:
        raise ValueError("pendulum parameters 'damping' and 'alpha' must be non-negative")
    least = -v["mass"] * v["gravity"] * v["com_length"]
    if v["energy_desired"] < least:
        raise ValueError(f"pendulum parameter 'energy_desired' ({v['energy_desired']:g} J) lies "
                         f"below the least energy a state has, -m g l = {least:.4g} J (hanging "
                         f"at rest)")
    params = np.array([v["mass"], v["com_length"], v["inertia"], v["gravity"], v["damping"],
                       v["alpha"], v["energy_desired"]], dtype=np.float64)
    m, l, inertia, g, b = v["mass"], v["com_length"], v["inertia"], v["gravity"], v["damping"]

    def reference_dynamics(x, u):
        acc = (u[:, 0] - m * g * l * np.sin(x[:, 0]) - b * x[:, 1]) / inertia
        return np.stack([x[:, 1], acc], axis=1)

    def reference_cost(x, u):
        e = 0.5 * inertia * x[:, 1] ** 2 - m * g * l * np.cos(x[:, 0])
        return v["alpha"] * (e - v["energy_desired"]) ** 2 + u[:, 0] ** 2

    return ModelInstance(
        name="pendulum", state_dim=2, action_dim=1, params=params,
        dynamics=dynamics, running_cost=running_cost, step=step,
        state_names=("theta", "theta_dot"), state_units=("rad", "rad/s"),
        action_names=("hip_torque",), action_units=("N*m",),
        periodic=(True, False), values=dict(v),
        reference_dynamics=reference_dynamics, reference_cost=reference_cost,
        state_bounds=((-np.pi, -12.0), (np.pi, 12.0)), action_bounds=((-1.8,), (1.8,)))


MODEL = Model(
    name="pendulum",
    description="Hip-suspended pendulum (Stilman 2005 Sec. II.C): keep the swing at a "
                "constant energy with cost alpha*(E - E_des)^2 + u^2.",
    params=(
        Param("mass", 0.86, "pendulum mass", "kg"),
        Param("com_length", 0.154, "hip to centre of mass", "m"),
        Param("inertia", 0.0306, "moment of inertia about the hip", "kg*m^2"),
        Param("gravity", 9.81, "gravitational acceleration", "m/s^2"),
        Param("damping", 0.0, "viscous hip friction b", "N*m*s/rad"),
        Param("alpha", 10.0, "weight of the energy error in the cost", "1/J^2"),
        Param("energy_desired", round(float(-_DEFAULT_MGL * np.cos(np.pi / 3)), 6),
              "desired energy E_des (default: a 60 degree swing)", "J"),
    ),
    build=_build,
)
