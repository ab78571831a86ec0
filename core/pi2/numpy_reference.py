"""RABBIT under the HZD controller in plain NumPy: the tests' oracle for the closed-loop kernel
(``core.models.rabbit.hzd.closed_loop``) and the benchmark's baseline (``bench/pi2_rollouts.py``).

Derived independently of the kernels: D(q) from the links' centre-of-mass Jacobians, the
Coriolis and gravity terms from complex-step derivatives of D and of the potential energy, the
force on the torso top from the complex-step Jacobian of its position, the Bezier basis from
its binomial formula, and the torques from the decoupling matrix L_g L_f y = Y D⁻¹ B itself.
"""

from __future__ import annotations

from math import comb

import numpy as np

from core.models.rabbit.params import (COM, COULOMB, FEMUR, FORCE, GRAVITY, INERTIA, LENGTH,
                                       MASS, TIBIA, TORSO, VISCOUS)

C = np.array([-1.0, 0.0, -0.5, 0.0, -1.0])
STEP = 1e-20


def _down(theta):
    return np.array([-np.sin(theta), np.cos(theta)])


def links(q, p):
    """[(mass, inertia, centre of mass, absolute angle)] of stance femur, stance tibia, swing
    femur, swing tibia and torso, with the torso-top position; complex q is allowed."""
    t_f1, t_f2, t_t = q[0] + q[4], q[1] + q[4], q[4]
    t_s1, t_s2 = t_f1 - q[2], t_f2 - q[3]
    lf, lt, lT = p[LENGTH + FEMUR], p[LENGTH + TIBIA], p[LENGTH + TORSO]
    hip = -lt * _down(t_s1) - lf * _down(t_f1)          # the stance foot at the origin
    out = [(p[MASS + FEMUR], p[INERTIA + FEMUR], hip + p[COM + FEMUR] * _down(t_f1), t_f1),
           (p[MASS + TIBIA], p[INERTIA + TIBIA], hip + lf * _down(t_f1) + p[COM + TIBIA] * _down(t_s1), t_s1),
           (p[MASS + FEMUR], p[INERTIA + FEMUR], hip + p[COM + FEMUR] * _down(t_f2), t_f2),
           (p[MASS + TIBIA], p[INERTIA + TIBIA], hip + lf * _down(t_f2) + p[COM + TIBIA] * _down(t_s2), t_s2),
           (p[MASS + TORSO], p[INERTIA + TORSO], hip + p[COM + TORSO] * _down(t_t), t_t)]
    return out, hip + lT * _down(t_t)


def _jacobian(f, q):
    """Complex-step Jacobian of the real function f at q (columns: ∂f/∂q_k)."""
    cols = []
    for k in range(5):
        dq = q.astype(complex)
        dq[k] += 1j * STEP
        cols.append(np.imag(f(dq)) / STEP)
    return np.stack(cols, axis=-1)


def mass_matrix(q, p):
    """D(q) = Σ m Jᵀ J + I wᵀ w over the links, with the centre-of-mass Jacobians J written
    out by hand; analytic in q, so complex q gives complex-step derivatives."""
    parts, _ = links(q, p)
    lf, lt = p[LENGTH + FEMUR], p[LENGTH + TIBIA]
    t_f1, t_f2, t_t = q[0] + q[4], q[1] + q[4], q[4]
    t_s1, t_s2 = t_f1 - q[2], t_f2 - q[3]

    def d_down(theta, grad):           # ∂(−sin θ, cos θ)/∂q = (−cos θ, −sin θ) ⊗ ∂θ/∂q
        return np.outer(np.array([-np.cos(theta), -np.sin(theta)]), grad)

    g = {"f1": np.array([1, 0, 0, 0, 1.0]), "f2": np.array([0, 1, 0, 0, 1.0]),
         "s1": np.array([1, 0, -1, 0, 1.0]), "s2": np.array([0, 1, 0, -1, 1.0]),
         "t": np.array([0, 0, 0, 0, 1.0])}
    j_hip = -lt * d_down(t_s1, g["s1"]) - lf * d_down(t_f1, g["f1"])
    jac = [j_hip + p[COM + FEMUR] * d_down(t_f1, g["f1"]),
           j_hip + lf * d_down(t_f1, g["f1"]) + p[COM + TIBIA] * d_down(t_s1, g["s1"]),
           j_hip + p[COM + FEMUR] * d_down(t_f2, g["f2"]),
           j_hip + lf * d_down(t_f2, g["f2"]) + p[COM + TIBIA] * d_down(t_s2, g["s2"]),
           j_hip + p[COM + TORSO] * d_down(t_t, g["t"])]
    grads = [g["f1"], g["s1"], g["f2"], g["s2"], g["t"]]
    D = np.zeros((5, 5), dtype=complex)
    for (m, inertia, _, _), J, w in zip(parts, jac, grads):
        D = D + m * J.T @ J + inertia * np.outer(w, w)
    return D


def potential(q, p):
    parts, _ = links(q, p)
    return sum(m * p[GRAVITY] * c[1] for m, _, c, _ in parts)


def dynamics_terms(q, qd, p):
    """D, H = C q̇ + G (Christoffel symbols from complex-step ∂D/∂q) and F = −F_fr + J_topᵀF_ext."""
    D = np.real(mass_matrix(q.astype(complex), p))
    dD = np.empty((5, 5, 5))                 # dD[k] = ∂D/∂q_k
    for k in range(5):
        s = q.astype(complex)
        s[k] += 1j * STEP
        dD[k] = np.imag(mass_matrix(s, p)) / STEP
    H = np.empty(5)
    for i in range(5):
        H[i] = sum((dD[k, i, j] - 0.5 * dD[i, j, k]) * qd[j] * qd[k] for j in range(5) for k in range(5))
    H += _jacobian(lambda s: np.array([potential(s, p)]), q)[0]
    J_top = _jacobian(lambda s: links(s, p)[1], q)
    F = J_top.T @ p[FORCE:FORCE + 2]
    F[:4] -= p[VISCOUS:VISCOUS + 4] * qd[:4] + p[COULOMB:COULOMB + 4] * np.sign(qd[:4])
    return D, H, F


def bezier(L, s):
    g = np.array([comb(L, m) * s**m * (1 - s)**(L - m) for m in range(L + 1)])
    dg = np.array([comb(L, m) * (m * s**(m - 1) * (1 - s)**(L - m) if m else 0.0)
                   - comb(L, m) * ((L - m) * s**m * (1 - s)**(L - m - 1) if m < L else 0.0)
                   for m in range(L + 1)])
    ddg = np.zeros(L + 1)
    for m in range(L + 1):
        a = m * (m - 1) * s**(m - 2) * (1 - s)**(L - m) if m >= 2 else 0.0
        b = -2 * m * (L - m) * s**(m - 1) * (1 - s)**(L - m - 1) if 1 <= m <= L - 1 else 0.0
        c = (L - m) * (L - m - 1) * s**m * (1 - s)**(L - m - 2) if m <= L - 2 else 0.0
        ddg[m] = comb(L, m) * (a + b + c)
    return g, dg, ddg


def torques(x, theta, z_plus, z_minus, model, kp=500.0, kd=50.0, limit=np.inf):
    """u of eq. (3.2) on the controller's model: (L_g L_f y)⁻¹ (−K_P y − K_D ẏ − L_f² y)."""
    q, qd = x[:5], x[5:]
    span = z_minus - z_plus
    z, zd = C @ q, C @ qd
    g, dg, ddg = bezier(theta.shape[1] - 1, (z - z_plus) / span)
    h, h1, h2 = theta @ g, theta @ dg / span, theta @ ddg / span**2
    y, yd = q[:4] - h, qd[:4] - h1 * zd
    D, H, F = dynamics_terms(q, qd, model)
    Y = np.hstack([np.eye(4), np.zeros((4, 1))]) - np.outer(h1, C)
    B = np.vstack([np.eye(4), np.zeros((1, 4))])
    decoupling = Y @ np.linalg.solve(D, B)
    lf2 = Y @ np.linalg.solve(D, F - H) - h2 * zd**2
    return np.clip(np.linalg.solve(decoupling, -kp * y - kd * yd - lf2), -limit, limit)


def closed_loop(x, theta, z_plus, z_minus, plant_params, model=None, kp=500.0, kd=50.0,
                limit=np.inf):
    """ẋ of the plant under the controller (whose model defaults to the plant)."""
    u = torques(x, theta, z_plus, z_minus, plant_params if model is None else model, kp, kd, limit)
    return plant(x, u, plant_params)


def plant(x, u, p):
    """ẋ of the plant under torques u."""
    D, H, F = dynamics_terms(x[:5], x[5:], p)
    return np.concatenate([x[5:], np.linalg.solve(D, np.append(u, 0.0) + F - H)])


def rk4_held(x, u, dt, p):
    """One RK4 step of the plant with u held, as the walks apply the controller."""
    k1 = plant(x, u, p)
    k2 = plant(x + 0.5 * dt * k1, u, p)
    k3 = plant(x + 0.5 * dt * k2, u, p)
    k4 = plant(x + dt * k3, u, p)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
