"""One DDP / minimax-DDP iteration in plain NumPy: the tests' oracle for the Numba kernels and
the benchmarks' baseline (``bench/ddp_iteration.py``), with the models' steps written out
again in NumPy. Same maths as ``core.ddp.kernels``: central-difference Jacobians, the
finite-difference Hessian of V_x·F, the joint (δu, δw) solve, no feature term."""

from __future__ import annotations

import numpy as np

from core.ddp.derivatives import HESSIAN_STEP, JACOBIAN_STEP


def swing_leg_step(x, u, w, p, dt):
    """``core.models.swing_leg.step`` in NumPy."""
    m1, l1, i1, m2, l2, i2, g, mu1, mu2 = p
    c1, c2 = 0.5 * l1, 0.5 * l2
    tau = u + (w if len(w) else 0.0)

    def rhs(s):
        cos2, sin2 = np.cos(s[1]), np.sin(s[1])
        mass = np.array([[i1 + i2 + m1 * c1 ** 2 + m2 * (l1 ** 2 + c2 ** 2 + 2 * l1 * c2 * cos2),
                          i2 + m2 * (c2 ** 2 + l1 * c2 * cos2)],
                         [i2 + m2 * (c2 ** 2 + l1 * c2 * cos2), i2 + m2 * c2 ** 2]])
        h = m2 * l1 * c2 * sin2
        grav = np.array([(m1 * c1 + m2 * l1) * g * np.sin(s[0]) + m2 * c2 * g * np.sin(s[0] + s[1]),
                         m2 * c2 * g * np.sin(s[0] + s[1])])
        force = tau - np.array([mu1, mu2]) * s[2:] + np.array([h * s[3] * (2 * s[2] + s[3]),
                                                               -h * s[2] ** 2]) - grav
        return np.concatenate([s[2:], np.linalg.solve(mass, force)])

    return _rk4(rhs, x, dt)


def five_link_step(x, u, w, p, dt):
    """``core.models.five_link.step`` in NumPy."""
    m, length, inertia, c, g, mu = p[0:5], p[5:10], p[10:15], p[15:20], p[20], p[21:25]
    sign = np.array([1, 1, 1, -1, -1])
    path = [[], [0], [0, 1], [0, 1], [0, 1, 3]]
    lever = np.zeros((5, 5))
    for i in range(5):
        for k in path[i]:
            lever[i, k] = sign[k] * length[k]
        lever[i, i] = sign[i] * c[i]
    t = np.tril(np.ones((5, 5)))
    w = w if len(w) else np.zeros(5)

    def rhs(s):
        q, qd = s[:5], s[5:]
        phi, phid = t @ q, t @ qd
        cc = np.einsum("i,ij,ik->jk", m, lever, lever)
        diff = phi[:, None] - phi[None, :]
        mass = t.T @ (cc * np.cos(diff) + np.diag(inertia)) @ t
        h = (cc * np.sin(diff)) @ (phid ** 2) - g * (m @ lever) * np.sin(phi)
        force = np.concatenate([[w[0]], u + w[1:] - mu * qd[1:]]) - t.T @ h
        return np.concatenate([qd, np.linalg.solve(mass, force)])

    return _rk4(rhs, x, dt)


def _rk4(rhs, x, dt):
    k1 = rhs(x)
    k2 = rhs(x + 0.5 * dt * k1)
    k3 = rhs(x + 0.5 * dt * k2)
    k4 = rhs(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _split(step, v, n, m, p, dt):
    return step(v[:n], v[n:n + m], v[n + m:], p, dt)


def jacobian(step, v, n, m, p, dt):
    cols = []
    for j in range(len(v)):
        h = JACOBIAN_STEP * max(1.0, abs(v[j]))
        e = np.zeros_like(v)
        e[j] = h
        cols.append((_split(step, v + e, n, m, p, dt) - _split(step, v - e, n, m, p, dt)) / (2 * h))
    return np.array(cols).T


def contracted_hessian(step, v, n, m, p, dt, lam):
    d = len(v)
    g = lambda z: lam @ _split(step, z, n, m, p, dt)  # noqa: E731
    hs = [HESSIAN_STEP * max(1.0, abs(v[a])) for a in range(d)]
    eye = np.eye(d)
    hess, centre = np.empty((d, d)), g(v)
    up = [g(v + hs[a] * eye[a]) for a in range(d)]
    down = [g(v - hs[a] * eye[a]) for a in range(d)]
    for a in range(d):
        ea = hs[a] * eye[a]
        hess[a, a] = (up[a] - 2 * centre + down[a]) / hs[a] ** 2
        for b in range(a):
            eb = hs[b] * eye[b]
            forward = g(v + ea + eb) - up[a] - up[b] + centre
            backward = g(v - ea - eb) - down[a] - down[b] + centre
            hess[a, b] = hess[b, a] = (forward + backward) / (2 * hs[a] * hs[b])
    return hess


def backward(step, pb, x, u, w, mu=0.0):
    """(k, K, ΔV1, ΔV2) of one backward pass about (x, u, w), terminal Φ = quadratic P_N."""
    steps, n, m = len(u), x.shape[1], u.shape[1]
    nz = m + w.shape[1]
    e = x[-1] - pb.x_ref[-1]
    vx, vxx = 2 * pb.P_N @ e, 2 * pb.P_N
    r_zz = np.zeros((nz, nz))
    r_zz[:m, :m], r_zz[m:, m:] = 2 * pb.R, -2 * pb.G
    ks, gains, dv1, dv2 = np.zeros((steps, nz)), np.zeros((steps, nz, n)), 0.0, 0.0
    for i in range(steps - 1, -1, -1):
        v = np.concatenate([x[i], u[i], w[i]])
        jac = jacobian(step, v, n, m, pb.params, pb.dt)
        fx, fz = jac[:, :n], jac[:, n:]
        qx = 2 * pb.P @ (x[i] - pb.x_ref[i]) + fx.T @ vx
        qz = np.concatenate([2 * pb.R @ u[i], -2 * pb.G @ w[i]]) + fz.T @ vx
        qxx, qzx, qzz = 2 * pb.P + fx.T @ vxx @ fx, fz.T @ vxx @ fx, r_zz + fz.T @ vxx @ fz
        if pb.second_order:
            hess = contracted_hessian(step, v, n, m, pb.params, pb.dt, vx)
            qxx, qzx, qzz = qxx + hess[:n, :n], qzx + hess[n:, :n], qzz + hess[n:, n:]
        qzz = qzz + mu * np.diag([1.0] * m + [-1.0] * (nz - m))
        k, gain = -np.linalg.solve(qzz, qz), -np.linalg.solve(qzz, qzx)
        ks[i], gains[i] = k, gain
        vx = qx + gain.T @ qzz @ k + gain.T @ qz + qzx.T @ k
        vxx = qxx + gain.T @ qzz @ gain + gain.T @ qzx + qzx.T @ gain
        vxx = 0.5 * (vxx + vxx.T)
        dv1, dv2 = dv1 + k @ qz, dv2 + 0.5 * k @ qzz @ k
    return ks, gains, dv1, dv2


def forward(step, pb, x, u, w, ks, gains, alpha):
    """The rolled-out trajectory and total cost of z = z̄ + α k + K (x − x̄)."""
    m = u.shape[1]
    new_x, new_u, new_w = np.empty_like(x), np.empty_like(u), np.empty_like(w)
    new_x[0] = pb.x0
    cost = 0.0
    for i in range(len(u)):
        dz = alpha * ks[i] + gains[i] @ (new_x[i] - x[i])
        new_u[i], new_w[i] = u[i] + dz[:m], w[i] + dz[m:]
        e = new_x[i] - pb.x_ref[i]
        cost += e @ pb.P @ e + new_u[i] @ pb.R @ new_u[i] - new_w[i] @ pb.G @ new_w[i]
        new_x[i + 1] = step(new_x[i], new_u[i], new_w[i], pb.params, pb.dt)
    e = new_x[-1] - pb.x_ref[-1]
    return new_x, new_u, new_w, cost + e @ pb.P_N @ e


__all__ = ["backward", "five_link_step", "forward", "swing_leg_step"]
