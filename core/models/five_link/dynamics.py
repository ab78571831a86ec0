"""Single-support dynamics of the five-link planar biped (Numba kernels).

Coordinates (x forward, z up, the stance foot pinned at the origin). Every angle is a
rotation about +y, so a positive angle turns a link's upward direction towards +x; these are
exactly the hinge angles of the MJCF chain in ``mjcf.py``.

    q1 = θ1   absolute angle of the stance shank from the upward vertical (the ankle, unactuated)
    q2 = θ2   stance knee: stance thigh relative to the stance shank (flexion is negative)
    q3 = θ3   stance hip: torso relative to the stance thigh
    q4 = θ4   swing hip: swing thigh relative to the torso
    q5 = θ5   swing knee: swing shank relative to the swing thigh (flexion is positive)

With every q = 0 the robot stands straight: stance leg and torso up, swing leg hanging down.
The links' absolute angles are the partial sums φ_k = q1 + … + qk; stance shank, stance thigh
and torso point along (sin φ, cos φ) from their proximal joint, the swing thigh and shank
along −(sin φ, cos φ). Both hips are at the top of the stance thigh; the torso (link 3,
0.01 m) sticks up from there. Torque τ_j (j = 1..4) acts on joint j, i.e. on q_{j+1};
the disturbance w0 acts on the ankle (q1), w_j is added to τ_j (paper eq. 7), and the joints'
viscous friction adds −μ_j q̇_{j+1} (paper eq. 12).

State x = (q1..q5, q̇1..q̇5), torques u (4,), disturbances w (5,).
"""

import numpy as np
from numba import njit

from core.linear_solve import solve
from core.no_refcount import no_refcount
from core.models.five_link.params import COM, FRICTION, GRAVITY, INERTIA, LENGTH, MASS

N = 5
SIGN = np.array([1.0, 1.0, 1.0, -1.0, -1.0])
# PATH[i, k]: link k lies between the foot and link i (so link i moves with φ_k)
PATH = np.array([[0, 0, 0, 0, 0],
                 [1, 0, 0, 0, 0],
                 [1, 1, 0, 0, 0],
                 [1, 1, 0, 0, 0],
                 [1, 1, 0, 1, 0]], dtype=np.float64)
FOOT_PATH = np.array([1.0, 1.0, 0.0, 1.0, 1.0])


# The dynamics' scratch, rows of N: the levers a, their mass-weighted products C, M_φ, M and
# the cosines and sines of φ_j − φ_k (N rows each), then gravity's lever, φ, φ̇, h_φ, h and the
# generalised force
DYNAMICS_ROWS = 6 * N + 6
FORCE_ROW = 6 * N + 5


@no_refcount
def link_coefficients(p, a):
    """a[i, k]: lever of φ_k on link i's centre of mass: c_i = Σ_k a[i, k] (sin φ_k, cos φ_k)."""
    for i in range(N):
        for k in range(N):
            a[i, k] = PATH[i, k] * SIGN[k] * p[LENGTH + k]
        a[i, i] = SIGN[i] * p[COM + i]


@no_refcount
def absolute_angles(q, phi):
    s = 0.0
    for k in range(N):
        s += q[k]
        phi[k] = s


@no_refcount
def _link_sums(p, a, C, lever):
    """The levers a, C[j, k] = Σ_i m_i a[i, j] a[i, k] and gravity's lever[j] = Σ_i m_i a[i, j]."""
    link_coefficients(p, a)
    for j in range(N):
        g = 0.0
        for i in range(N):
            g += p[MASS + i] * a[i, j]
        lever[j] = g
        for k in range(N):
            c = 0.0
            for i in range(N):
                c += p[MASS + i] * a[i, j] * a[i, k]
            C[j, k] = c


@no_refcount
def _differences(phi, cosd, sind):
    """cos(φ_j − φ_k) and sin(φ_j − φ_k), each pair's computed once (cos is even, sin odd)."""
    for j in range(N):
        cosd[j, j], sind[j, j] = 1.0, 0.0
        for k in range(j):
            c, s = np.cos(phi[j] - phi[k]), np.sin(phi[j] - phi[k])
            cosd[j, k], cosd[k, j], sind[j, k], sind[k, j] = c, c, s, -s


@no_refcount
def _mass_matrix(cosd, p, C, mphi, M):
    """M = Tᵀ M_φ T with M_φ[j, k] = C_jk cos(φ_j − φ_k) + δ_jk I_j."""
    for j in range(N):
        for k in range(N):
            mphi[j, k] = C[j, k] * cosd[j, k]
        mphi[j, j] += p[INERTIA + j]
    # q_a turns every φ_j with j >= a, so (Tᵀ M_φ T)[a, b] sums M_φ over j >= a, k >= b
    for r in range(N):
        for c in range(N):
            s = 0.0
            for j in range(r, N):
                for k in range(c, N):
                    s += mphi[j, k]
            M[r, c] = s


@no_refcount
def _bias(phi, phid, sind, p, C, lever, hphi, h):
    """Coriolis, centrifugal and gravity terms h(q, q̇) of M q̈ + h = Q."""
    for j in range(N):
        s = 0.0
        for k in range(N):
            s += C[j, k] * sind[j, k] * phid[k] * phid[k]
        hphi[j] = s - p[GRAVITY] * lever[j] * np.sin(phi[j])
    for r in range(N):
        s = 0.0
        for j in range(r, N):
            s += hphi[j]
        h[r] = s


@no_refcount
def _mass_terms(q, p, work, M):
    """M at q, with what the bias terms share (a, C, the cosines and sines, gravity's lever,
    φ) left in ``work``'s rows (DYNAMICS_ROWS, N)."""
    a, C, mphi = work[:N], work[N:2 * N], work[2 * N:3 * N]
    cosd, sind, lever, phi = work[4 * N:5 * N], work[5 * N:6 * N], work[6 * N], work[6 * N + 1]
    _link_sums(p, a, C, lever)
    absolute_angles(q, phi)
    _differences(phi, cosd, sind)
    _mass_matrix(cosd, p, C, mphi, M)


@njit(cache=True, error_model="numpy")
def mass_matrix(q, p, M):
    """The 5×5 mass matrix in q."""
    _mass_terms(q, p, np.empty((DYNAMICS_ROWS, N)), M)


@no_refcount
def equations(x, u, w, p, work, M):
    """M q̈ = f at (x, u, w): M into ``M`` and f = B (u + w_1..4) + e_ankle w0 − h − friction
    into work's last row (``FORCE_ROW``), with what the bias terms share (the levers, C, the
    cosines and sines, gravity's lever, φ, φ̇) left in ``work`` (DYNAMICS_ROWS, N)."""
    _mass_terms(x[:N], p, work, M)
    C, sind = work[N:2 * N], work[5 * N:6 * N]
    lever, phi, phid, hphi, h, f = (work[6 * N], work[6 * N + 1], work[6 * N + 2],
                                    work[6 * N + 3], work[6 * N + 4], work[FORCE_ROW])
    absolute_angles(x[N:], phid)
    _bias(phi, phid, sind, p, C, lever, hphi, h)
    disturbed = w.shape[0] == N
    f[0] = (w[0] if disturbed else 0.0) - h[0]
    for j in range(1, N):
        f[j] = u[j - 1] + (w[j] if disturbed else 0.0) - p[FRICTION + j - 1] * x[N + j] - h[j]


@no_refcount
def _accelerations(x, u, w, p, work, qdd):
    """``accelerations`` in the caller's scratch ``work`` (DYNAMICS_ROWS, N)."""
    M = work[3 * N:4 * N]
    equations(x, u, w, p, work, M)
    solve(M, work[FORCE_ROW], qdd)


@njit(cache=True, error_model="numpy")
def accelerations(x, u, w, p, qdd):
    """q̈ from M q̈ = B (u + w_1..4) + e_ankle w0 − h − friction; an empty ``w`` is no
    disturbance (standard DDP passes none)."""
    _accelerations(x, u, w, p, np.empty((DYNAMICS_ROWS, N)), qdd)


@no_refcount
def _continuous(x, u, w, p, work, dx):
    _accelerations(x, u, w, p, work, dx[N:])
    for i in range(N):
        dx[i] = x[N + i]


@no_refcount
def rk4_step(x, u, w, p, dt, stages, work, out):
    """``step`` in the caller's scratch: ``stages`` (6, 2N), ``work`` (DYNAMICS_ROWS, N)."""
    d = x.shape[0]
    x0, k1, k2, k3, k4, tmp = stages[0], stages[1], stages[2], stages[3], stages[4], stages[5]
    for i in range(d):
        x0[i] = x[i]
    _continuous(x0, u, w, p, work, k1)
    for i in range(d):
        tmp[i] = x0[i] + 0.5 * dt * k1[i]
    _continuous(tmp, u, w, p, work, k2)
    for i in range(d):
        tmp[i] = x0[i] + 0.5 * dt * k2[i]
    _continuous(tmp, u, w, p, work, k3)
    for i in range(d):
        tmp[i] = x0[i] + dt * k3[i]
    _continuous(tmp, u, w, p, work, k4)
    for i in range(d):
        out[i] = x0[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, error_model="numpy")
def step(x, u, w, p, dt, out):
    """One RK4 step of ``dt`` with u and w held; ``out`` may alias ``x``. Its two scratch
    arrays are its only allocations (the kernels below it have none, nor reference counts)."""
    rk4_step(x, u, w, p, dt, np.empty((6, 2 * N)), np.empty((DYNAMICS_ROWS, N)), out)


@no_refcount
def point_jacobian(q, p, lever, J):
    """Position (x, z) of Σ_k lever[k] (sin φ_k, cos φ_k) and its 2×5 Jacobian in q."""
    px, pz = 0.0, 0.0
    for a in range(N):
        J[0, a] = 0.0
        J[1, a] = 0.0
    phi = 0.0
    for k in range(N):
        phi += q[k]                  # φ_k, as absolute_angles sums it
        px += lever[k] * np.sin(phi)
        pz += lever[k] * np.cos(phi)
        dx, dz = lever[k] * np.cos(phi), -lever[k] * np.sin(phi)
        for a in range(k + 1):       # φ_k depends on q_a for a <= k
            J[0, a] += dx
            J[1, a] += dz
    return px, pz


@njit(cache=True, error_model="numpy")
def foot_lever(p):
    lever = np.empty(N)
    for k in range(N):
        lever[k] = FOOT_PATH[k] * SIGN[k] * p[LENGTH + k]
    return lever


@njit(cache=True, error_model="numpy")
def com_lever(p):
    a = np.empty((N, N))
    link_coefficients(p, a)
    lever = np.zeros(N)
    total = 0.0
    for i in range(N):
        total += p[MASS + i]
        for k in range(N):
            lever[k] += p[MASS + i] * a[i, k]
    for k in range(N):
        lever[k] /= total
    return lever


@no_refcount
def point_state(x, p, lever, J):
    """Position and velocity (x, z, vx, vz) of the point of ``lever``; ``J`` (2, N) scratch."""
    px, pz = point_jacobian(x[:N], p, lever, J)
    vx, vz = 0.0, 0.0
    for a in range(N):
        vx += J[0, a] * x[N + a]
        vz += J[1, a] * x[N + a]
    return px, pz, vx, vz


@njit(cache=True, error_model="numpy")
def swing_foot(x, p):
    """Swing-foot position and velocity (x, z, vx, vz) relative to the stance foot."""
    return point_state(x, p, foot_lever(p), np.empty((2, N)))


@njit(cache=True, error_model="numpy")
def com(x, p):
    """Centre of mass position and velocity (x, z, vx, vz) relative to the stance foot."""
    return point_state(x, p, com_lever(p), np.empty((2, N)))


@njit(cache=True, error_model="numpy")
def com_velocity(x, p):
    """(vx, vz) of the centre of mass; vx is the paper's v(x) in eq. 9."""
    _, _, vx, vz = com(x, p)
    return vx, vz


@njit(cache=True, error_model="numpy")
def hip(x, p):
    """Hip position (x, z) relative to the stance foot."""
    phi = np.empty(N)
    absolute_angles(x[:N], phi)
    return hip_at(phi, p)


@no_refcount
def hip_at(phi, p):
    """``hip`` from the links' absolute angles φ."""
    return (p[LENGTH] * np.sin(phi[0]) + p[LENGTH + 1] * np.sin(phi[1]),
            p[LENGTH] * np.cos(phi[0]) + p[LENGTH + 1] * np.cos(phi[1]))


@njit(cache=True, error_model="numpy")
def energy(x, p):
    """Kinetic plus potential energy (zero potential at the stance foot's height)."""
    q, qd = x[:N], x[N:]
    M = np.empty((N, N))
    mass_matrix(q, p, M)
    kinetic = 0.0
    for r in range(N):
        for c in range(N):
            kinetic += 0.5 * qd[r] * M[r, c] * qd[c]
    total = 0.0
    for i in range(N):
        total += p[MASS + i]
    _, zc, _, _ = com(x, p)
    return kinetic + total * p[GRAVITY] * zc


@njit(cache=True, error_model="numpy")
def angular_momentum(x, p, ox, oz):
    """Angular momentum (about +y) of the whole robot about the point (ox, oz)."""
    a = np.empty((N, N))
    link_coefficients(p, a)
    phi, phid = np.empty(N), np.empty(N)
    absolute_angles(x[:N], phi)
    absolute_angles(x[N:], phid)
    total = 0.0
    for i in range(N):
        cx, cz, vx, vz = 0.0, 0.0, 0.0, 0.0
        for k in range(N):
            cx += a[i, k] * np.sin(phi[k])
            cz += a[i, k] * np.cos(phi[k])
            vx += a[i, k] * np.cos(phi[k]) * phid[k]
            vz -= a[i, k] * np.sin(phi[k]) * phid[k]
        total += p[MASS + i] * ((cz - oz) * vx - (cx - ox) * vz) + p[INERTIA + i] * phid[i]
    return total
