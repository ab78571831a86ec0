"""The two-link swing leg of Morimoto, Zeglin and Atkeson 2003, Sec. V (Fig. 3).

A thigh and a shank hanging from a fixed hip, in the sagittal plane. State
x = (θ1, θ2, θ̇1, θ̇2): θ1 the hip angle of the thigh from the downward vertical (positive
forward), θ2 the knee angle of the shank relative to the thigh. Torques u = (τ_hip, τ_knee);
disturbances w = (w1, w2) are added to them (the paper's minimax disturbance, eq. 7). Joint
friction τ = −μ θ̇ (eq. 12) is the unmodelled disturbance of the tests. Links: the robot's thigh
and shank of Table I (link 2 and link 1), centres of mass at mid-length.

    M(θ) θ̈ + c(θ, θ̇) + g(θ) = u + w − μ θ̇

``step`` is one RK4 step of length dt with u and w held: the discrete model x_{i+1} = F(x_i,
u_i, w_i) the DDP optimises (``core.ddp``); ``jacobian`` is its analytic F_v, which the DDP
linearisation takes instead of differencing the step.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from core.integration import rk4, rk4_jacobian
from core.no_refcount import no_refcount

M1, L1, I1, M2, L2, I2, GRAVITY, MU1, MU2 = range(9)
N_STATE, N_CONTROL, N_DISTURBANCE = 4, 2, 2


def params(thigh_mass=0.43, thigh_length=0.2, thigh_inertia=4.29e-4, shank_mass=0.05,
           shank_length=0.2, shank_inertia=1.75e-4, gravity=9.81, hip_friction=0.0,
           knee_friction=0.0) -> np.ndarray:
    """Packed parameters (Table I's links 2 and 1 by default); ValueError if not physical."""
    values = dict(thigh_mass=thigh_mass, thigh_length=thigh_length, thigh_inertia=thigh_inertia,
                  shank_mass=shank_mass, shank_length=shank_length, shank_inertia=shank_inertia,
                  gravity=gravity)
    for name, v in values.items():
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"'{name}' must be positive")
    for name, v in (("hip_friction", hip_friction), ("knee_friction", knee_friction)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"'{name}' must be finite and >= 0")
    return np.array([thigh_mass, thigh_length, thigh_inertia, shank_mass, shank_length,
                     shank_inertia, gravity, hip_friction, knee_friction], dtype=np.float64)


@no_refcount
def _terms(x, p):
    """M(θ2)'s entries m11, m12, m22, the Coriolis factor h = m2 l1 c2 sin θ2, and gravity's
    torques g1, g2 (c1, c2 the links' half lengths)."""
    c1, c2 = 0.5 * p[L1], 0.5 * p[L2]
    cos2, sin2 = np.cos(x[1]), np.sin(x[1])
    m11 = p[I1] + p[I2] + p[M1] * c1 * c1 + p[M2] * (p[L1] ** 2 + c2 * c2 + 2 * p[L1] * c2 * cos2)
    m12 = p[I2] + p[M2] * (c2 * c2 + p[L1] * c2 * cos2)
    m22 = p[I2] + p[M2] * c2 * c2
    h = p[M2] * p[L1] * c2 * sin2
    g1 = (p[M1] * c1 + p[M2] * p[L1]) * p[GRAVITY] * np.sin(x[0]) \
        + p[M2] * c2 * p[GRAVITY] * np.sin(x[0] + x[1])
    g2 = p[M2] * c2 * p[GRAVITY] * np.sin(x[0] + x[1])
    return m11, m12, m22, h, g1, g2


@no_refcount
def _accelerations(x, tau0, tau1, p):
    """θ̈ (two floats) for state ``x`` and total joint torques τ, friction included."""
    m11, m12, m22, h, g1, g2 = _terms(x, p)
    return _solved(x, tau0, tau1, p, m11, m12, m22, h, g1, g2)


@no_refcount
def _solved(x, tau0, tau1, p, m11, m12, m22, h, g1, g2):
    """θ̈ = M⁻¹ b from ``_terms``' values."""
    b1 = tau0 - p[MU1] * x[2] + h * x[3] * (2 * x[2] + x[3]) - g1
    b2 = tau1 - p[MU2] * x[3] - h * x[2] * x[2] - g2
    det = m11 * m22 - m12 * m12
    return (m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det


@no_refcount
def rates(x, u, w, p, A, qdd):
    """θ̈ into ``qdd`` and ∂θ̈/∂(x, u, w) into A (2, 6 + len(w)): θ̈ = M⁻¹ b, so ∂θ̈/∂x_j =
    M⁻¹ (∂b/∂x_j − ∂M/∂x_j θ̈), where only θ2 moves M, and ∂θ̈/∂u = ∂θ̈/∂w = M⁻¹."""
    disturbed = w.shape[0] == 2
    tau0, tau1 = u[0] + (w[0] if disturbed else 0.0), u[1] + (w[1] if disturbed else 0.0)
    m11, m12, m22, h, g1, g2 = _terms(x, p)
    a0, a1 = _solved(x, tau0, tau1, p, m11, m12, m22, h, g1, g2)
    qdd[0], qdd[1] = a0, a1
    c2 = 0.5 * p[L2]
    dm = p[M2] * p[L1] * c2 * np.sin(x[1])          # −∂m12/∂θ2 = −½ ∂m11/∂θ2
    dh = p[M2] * p[L1] * c2 * np.cos(x[1])
    shank = p[M2] * c2 * p[GRAVITY] * np.cos(x[0] + x[1])
    thigh = (p[M1] * 0.5 * p[L1] + p[M2] * p[L1]) * p[GRAVITY] * np.cos(x[0])
    det = m11 * m22 - m12 * m12
    for j in range(A.shape[1]):
        if j == 0:
            r1, r2 = -thigh - shank, -shank
        elif j == 1:
            r1 = dh * x[3] * (2 * x[2] + x[3]) - shank + 2.0 * dm * a0 + dm * a1
            r2 = -dh * x[2] * x[2] - shank + dm * a0
        elif j == 2:
            r1, r2 = -p[MU1] + 2.0 * h * x[3], -2.0 * h * x[2]
        elif j == 3:
            r1, r2 = 2.0 * h * (x[2] + x[3]), -p[MU2]
        else:                                       # u's columns, then w's again
            r1, r2 = (1.0, 0.0) if j % 2 == 0 else (0.0, 1.0)
        A[0, j] = (m22 * r1 - m12 * r2) / det
        A[1, j] = (m11 * r2 - m12 * r1) / det


@njit(cache=True, error_model="numpy")
def accelerations(x, tau, p, qdd):
    """θ̈ for state ``x`` and total joint torques ``tau`` (2,), friction included."""
    qdd[0], qdd[1] = _accelerations(x, tau[0], tau[1], p)


@no_refcount
def dynamics(x, c, p, dx):
    """dx/dt with ``c`` = (u, w) stacked (4,)."""
    dx[2], dx[3] = _accelerations(x, c[0] + c[2], c[1] + c[3], p)
    dx[0], dx[1] = x[2], x[3]


@njit(cache=True, error_model="numpy")
def step(x, u, w, p, dt, out):
    """x_{i+1} = F(x_i, u_i, w_i): one RK4 step of ``dt`` with u and w held (its scratch, one
    array, is its only allocation)."""
    k = np.empty((6, 4))
    c = k[5]
    c[0], c[1] = u[0], u[1]
    c[2], c[3] = (w[0], w[1]) if w.shape[0] == 2 else (0.0, 0.0)
    rk4(dynamics, x, c, p, dt, 1, k[0], k[1], k[2], k[3], k[4], out)


@njit(cache=True, error_model="numpy")
def jacobian(x, u, w, p, dt, out):
    """F_v of ``step`` at v = (x, u, w), analytic, into ``out`` (4, 6 + len(w))."""
    rk4_jacobian(rates, x, u, w, p, dt, out)


def mjcf(p: np.ndarray, timestep: float = 0.001) -> str:
    """The leg as an MJCF model: hinges about −y so that positive angles swing forward (+x).
    The capsules are for looking at only (no mass, no contacts)."""
    c1, c2 = 0.5 * p[L1], 0.5 * p[L2]
    return f"""<mujoco model="swing_leg">
  <option timestep="{timestep}" gravity="0 0 {-p[GRAVITY]}" integrator="RK4"/>
  <worldbody>
    <body name="thigh" pos="0 0 0">
      <joint name="hip" type="hinge" axis="0 -1 0" damping="{p[MU1]}"/>
      <inertial pos="0 0 {-c1}" mass="{p[M1]}" diaginertia="{p[I1]} {p[I1]} {p[I1]}"/>
      <geom type="capsule" fromto="0 0 0 0 0 {-p[L1]}" size="0.01" contype="0" conaffinity="0" mass="0"/>
      <body name="shank" pos="0 0 {-p[L1]}">
        <joint name="knee" type="hinge" axis="0 -1 0" damping="{p[MU2]}"/>
        <inertial pos="0 0 {-c2}" mass="{p[M2]}" diaginertia="{p[I2]} {p[I2]} {p[I2]}"/>
        <geom type="capsule" fromto="0 0 0 0 0 {-p[L2]}" size="0.01" contype="0" conaffinity="0" mass="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="hip" joint="hip" gear="1"/>
    <motor name="knee" joint="knee" gear="1"/>
  </actuator>
</mujoco>
"""


__all__ = ["N_CONTROL", "N_DISTURBANCE", "N_STATE", "accelerations", "dynamics", "jacobian",
           "mjcf", "params", "rates", "step"]
