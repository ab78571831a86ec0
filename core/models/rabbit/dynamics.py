"""Single-support dynamics of RABBIT, eq. (3.1) of Anjidani et al. 2017 (Numba kernels).

Frame: x forward along the level ground, z up, the stance foot pinned at the origin. The
coordinates are Westervelt et al.'s (the paper's q = [q_b; q_n]): every link has an absolute
angle θ, counter-clockwise in the (x, z) plane from the upward vertical, of the vector from its
upper joint to its other end (hip → knee and knee → foot for the legs, hip → top for the
torso), so that a link points along u(θ) = (−sin θ, cos θ) and a leg hanging straight down has
θ = π. Then

    q1 = θ_femur1 − θ_torso   stance hip       q3 = θ_femur1 − θ_tibia1   stance knee
    q2 = θ_femur2 − θ_torso   swing hip        q4 = θ_femur2 − θ_tibia2   swing knee
    q5 = θ_torso              torso from the vertical (unactuated, cyclic)

and u1..u4 act on q1..q4 (B = [I₄; 0]). Walking towards +x, the stance hip angle q1
decreases: the paper's Θ of eq. (A.1) run from s = 0 to 1 and its q̇₀ (q̇1 < 0) do so. A
positive knee angle bends the knee forward, the foot behind it; the paper keeps the knees
positive (r_knee), and only with this sign do both feet touch the ground at both ends of the
eq. (A.1) gait (swing-foot height +0.01 m at s = 0 and −0.014 m at s = 1; with the opposite
sign −0.06 m and +0.05 m, and the swing foot never strikes). With
the joint friction F_fr and the force F_ext on the torso top (Jacobian J_top),

    D(q) q̈ + H(q, q̇) = B u − F_fr(q̇) + J_topᵀ F_ext,    H = C(q, q̇) q̇ + G(q).

State x = (q1..q5, q̇1..q̇5), torques u (4,), parameters p from ``params``.
"""

import numpy as np
from numba import njit

from core.integration import rk4
from core.no_refcount import no_refcount
from core.models.rabbit.linalg import cholesky, cholesky_solve
from core.models.rabbit.params import (COM, COULOMB, COUPLING, FEMUR, FORCE, GRAVITY, INERTIA,
                                       LENGTH, LINK_A, MASS, SLOPE, TIBIA, TOP_LEVER, TORSO,
                                       VISCOUS, WEIGHT)

N = 5
# absolute angles θ = (femur1, femur2, tibia1, tibia2, torso) = E q
E = np.array([[1.0, 0.0, 0.0, 0.0, 1.0],
              [0.0, 1.0, 0.0, 0.0, 1.0],
              [1.0, 0.0, -1.0, 0.0, 1.0],
              [0.0, 1.0, 0.0, -1.0, 1.0],
              [0.0, 0.0, 0.0, 0.0, 1.0]])
KIND = np.array([FEMUR, FEMUR, TIBIA, TIBIA, TORSO])   # which link's properties θ_k's link has
# E's nonzeros by column: q_a moves the angles E_ROWS[a, :E_COUNT[a]] by E_VALUES[a, ...]
E_COUNT = np.array([int(np.count_nonzero(E[:, a])) for a in range(N)])
E_ROWS = np.array([list(np.flatnonzero(E[:, a])) + [0] * (N - E_COUNT[a]) for a in range(N)])
E_VALUES = np.array([[E[r, a] for r in E_ROWS[a]] for a in range(N)])


@njit(cache=True, error_model="numpy")
def absolute_angles(q, theta):
    """θ = E q; the same map takes q̇ to θ̇."""
    theta[0] = q[0] + q[4]
    theta[1] = q[1] + q[4]
    theta[2] = q[0] - q[2] + q[4]
    theta[3] = q[1] - q[3] + q[4]
    theta[4] = q[4]


@njit(cache=True, error_model="numpy")
def hip_lever(p, lever):
    """hip = Σ_k lever[k] u(θ_k) from the stance foot."""
    lever[:] = 0.0
    lever[0] = -p[LENGTH + FEMUR]
    lever[2] = -p[LENGTH + TIBIA]


@njit(cache=True, error_model="numpy")
def swing_foot_lever(p, lever):
    hip_lever(p, lever)
    lever[1] = p[LENGTH + FEMUR]
    lever[3] = p[LENGTH + TIBIA]


@njit(cache=True, error_model="numpy")
def torso_top_lever(p, lever):
    hip_lever(p, lever)
    lever[4] = p[LENGTH + TORSO]


@njit(cache=True, error_model="numpy")
def link_levers(p, w, a):
    """A[i, k] at w[a + N i + k]: centre of mass of link i (ordered like θ) is
    Σ_k A[i, k] u(θ_k)."""
    lf, lt = p[LENGTH + FEMUR], p[LENGTH + TIBIA]
    cf, ct = p[COM + FEMUR], p[COM + TIBIA]
    for i in range(N * N):
        w[a + i] = 0.0
    w[a], w[a + 2] = -(lf - cf), -lt                                  # stance femur, below the hip
    w[a + N], w[a + N + 1], w[a + N + 2] = -lf, cf, -lt               # swing femur
    w[a + 2 * N + 2] = -(lt - ct)                                     # stance tibia
    w[a + 3 * N], w[a + 3 * N + 1], w[a + 3 * N + 2], w[a + 3 * N + 3] = -lf, lf, -lt, ct  # swing tibia
    w[a + 4 * N], w[a + 4 * N + 2], w[a + 4 * N + 4] = -lf, -lt, p[COM + TORSO]  # torso


@njit(cache=True, error_model="numpy")
def total_mass(p):
    return p[MASS + TORSO] + 2.0 * (p[MASS + FEMUR] + p[MASS + TIBIA])


@njit(cache=True, error_model="numpy")
def com_lever(p, lever):
    m = total_mass(p)
    for k in range(N):
        s = 0.0
        for i in range(N):
            s += p[MASS + KIND[i]] * p[LINK_A + N * i + k]
        lever[k] = s / m


@njit(cache=True, error_model="numpy")
def _coupling(p, w, a, cm):
    """Cm[j, k] = Σ_i m_i A[i, j] A[i, k] at w[cm + N j + k], the ``link_levers`` A at w[a:]:
    M_θ[j, k] = Cm[j, k] cos(θ_j − θ_k) + δ_jk I_j."""
    for j in range(N):
        for k in range(N):
            s = 0.0
            for i in range(N):
                s += p[MASS + KIND[i]] * w[a + N * i + j] * w[a + N * i + k]
            w[cm + N * j + k] = s


@njit(cache=True, error_model="numpy")
def derive(p):
    """Fill p's derived constants (``params``' LINK_A, COUPLING, WEIGHT, TOP_LEVER) from its
    masses and lengths."""
    link_levers(p, p, LINK_A)
    _coupling(p, p, LINK_A, COUPLING)
    for j in range(N):
        s = 0.0
        for k in range(N):
            s += p[MASS + KIND[k]] * p[LINK_A + N * k + j]
        p[WEIGHT + j] = s
    torso_top_lever(p, p[TOP_LEVER:TOP_LEVER + N])


# Scratch of the hot kernels: one flat vector that a walk allocates once, its blocks (matrices
# row-major) at these offsets from the base a caller gives. Indexing it by hand is the point:
# a view or a reshape per block cost a reference count or a C call on every call, about 37 %
# of the plant's time (741 → 467 ns, docs/benchmarks.md).
T_TRIG = 0                         # terms: sin θ, cos θ, θ̇ of the five angles (N each)
T_MTH = 15                         # M_θ, with h as a last column (N×(N+1))
T_D, T_H, T_F = 45, 70, 75         # terms' results: D (N×N), H, F
TERMS_WORK = 80
T_L, T_QDD = 80, 105               # _accelerations: D's Cholesky factor and q̈
DYN_WORK = 110


@no_refcount
def link_trig(x, w, t):
    """sin θ, cos θ and θ̇ of the five absolute angles θ = E q of the state x, at w[t:t + 3N]."""
    for k in range(N):
        th, thd = 0.0, 0.0
        for a in range(N):
            th += E[k, a] * x[a]
            thd += E[k, a] * x[N + a]
        w[t + k], w[t + N + k], w[t + 2 * N + k] = np.sin(th), np.cos(th), thd


@no_refcount
def terms(x, p, w, o):
    """D(q), H(q, q̇) = C(q, q̇) q̇ + G(q) and F = −F_v q̇ − F_s sgn(q̇) + J_topᵀ F_ext (the
    generalized forces besides the torques) of the state x in one pass, into w[o + T_D],
    w[o + T_H] and w[o + T_F]; D depends on q1..q4 only. w[o:o + TERMS_WORK] is its scratch,
    and the angles' sines, cosines and rates stay at w[o + T_TRIG]. The link constants A, Cm
    and the weights w_j come with p (``derive``).

    In absolute angles M_θ[j, k] = Cm[j, k] cos(θ_j − θ_k) + δ_jk I_j and
    h_j = Σ_k Cm[j, k] sin(θ_j − θ_k) θ̇_k² − g w_j sin θ_j; then D = Eᵀ M_θ E, H = Eᵀ h.
    The differences' sines and cosines come from the five angles' by the addition formulas.
    """
    trig, M, D, H, F = o + T_TRIG, o + T_MTH, o + T_D, o + T_H, o + T_F
    link_trig(x, w, trig)
    row = N + 1                          # M_θ's row length
    for j in range(N):
        sj, cj = w[trig + j], w[trig + N + j]
        h = 0.0
        for k in range(N):
            sk, ck, thd = w[trig + k], w[trig + N + k], w[trig + 2 * N + k]
            cm = p[COUPLING + N * j + k]
            w[M + row * j + k] = cm * (cj * ck + sj * sk)
            h += cm * (sj * ck - cj * sk) * thd * thd
        w[M + row * j + j] += p[INERTIA + KIND[j]]
        w[M + row * j + N] = h - p[GRAVITY] * p[WEIGHT + j] * sj
    for a in range(N):
        s = 0.0
        for i in range(E_COUNT[a]):
            s += E_VALUES[a, i] * w[M + row * E_ROWS[a, i] + N]
        w[H + a] = s
        for b in range(a, N):
            s = 0.0
            for i in range(E_COUNT[a]):
                for k in range(E_COUNT[b]):
                    s += E_VALUES[a, i] * E_VALUES[b, k] * w[M + row * E_ROWS[a, i] + E_ROWS[b, k]]
            w[D + N * a + b] = w[D + N * b + a] = s
    fx, fz = p[FORCE], p[FORCE + 1]
    for a in range(N):                   # J_topᵀ F_ext, J_top from −Σ_k lever_k u'(θ_k) E[k, a]
        s = 0.0
        for i in range(E_COUNT[a]):
            k = E_ROWS[a, i]
            s -= E_VALUES[a, i] * p[TOP_LEVER + k] * (w[trig + N + k] * fx + w[trig + k] * fz)
        w[F + a] = s
    for j in range(N - 1):
        v = x[N + j]
        w[F + j] -= p[VISCOUS + j] * v + p[COULOMB + j] * np.sign(v)


@njit(cache=True, error_model="numpy")
def mass_matrix(q, p, D):
    """The 5×5 inertia matrix D(q) (it depends on q1..q4 only)."""
    x = np.zeros(2 * N)
    x[:N] = q
    w = np.empty(TERMS_WORK)
    terms(x, p, w, 0)
    for a in range(N):
        for b in range(N):
            D[a, b] = w[T_D + N * a + b]


@njit(cache=True, error_model="numpy")
def bias(q, qd, p, H):
    """H(q, q̇) = C(q, q̇) q̇ + G(q)."""
    x = np.empty(2 * N)
    x[:N], x[N:] = q, qd
    w = np.empty(TERMS_WORK)
    terms(x, p, w, 0)
    for a in range(N):
        H[a] = w[T_H + a]


@njit(cache=True, error_model="numpy")
def point_jacobian(q, lever, J):
    """Position (x, z) of Σ_k lever[k] u(θ_k) from the stance foot, and its 2×5 Jacobian in q."""
    x, trig = np.zeros(2 * N), np.empty(3 * N)
    x[:N] = q
    link_trig(x, trig, 0)
    return _point_jacobian(trig, 0, lever, J)


@no_refcount
def _point_jacobian(trig, t, lever, J):
    """``point_jacobian`` from the angles' sines and cosines at trig[t:] (``link_trig``)."""
    for a in range(N):
        J[0, a], J[1, a] = _jacobian_column(trig, t, lever, a)
    return _point_position(trig, t, lever)


@no_refcount
def _point_position(trig, t, lever):
    px, pz = 0.0, 0.0
    for k in range(N):
        px -= lever[k] * trig[t + k]
        pz += lever[k] * trig[t + N + k]
    return px, pz


@no_refcount
def _jacobian_column(trig, t, lever, a):
    """Column a of the point's Jacobian: −Σ_k lever[k] u'(θ_k) E[k, a]."""
    jx, jz = 0.0, 0.0
    for k in range(N):
        jx -= lever[k] * trig[t + N + k] * E[k, a]
        jz -= lever[k] * trig[t + k] * E[k, a]
    return jx, jz


@njit(cache=True, error_model="numpy")
def point_acceleration(x, qdd, lever):
    """(ẍ, z̈) of the point Σ_k lever[k] u(θ_k): Σ_k lever[k] (u'(θ_k) θ̈_k − u(θ_k) θ̇_k²)."""
    trig = np.empty(3 * N)
    link_trig(x, trig, 0)
    return _point_acceleration(trig, 0, qdd, lever)


@no_refcount
def _point_acceleration(trig, t, qdd, lever):
    """``point_acceleration`` from the angles' sines, cosines and rates at trig[t:]."""
    ax, az = 0.0, 0.0
    for k in range(N):
        thdd = 0.0                       # θ̈_k = (E q̈)_k
        for a in range(N):
            thdd += E[k, a] * qdd[a]
        s, c = trig[t + k], trig[t + N + k]
        w2 = trig[t + 2 * N + k] * trig[t + 2 * N + k]
        ax += lever[k] * (-c * thdd + s * w2)
        az += lever[k] * (-s * thdd - c * w2)
    return ax, az


@njit(cache=True, error_model="numpy")
def point_state(x, lever):
    trig = np.empty(3 * N)
    link_trig(x, trig, 0)
    return _point_state(x, trig, 0, lever)


@no_refcount
def _point_state(x, trig, t, lever):
    """Position and velocity of the point Σ_k lever[k] u(θ_k), given θ's sines and cosines
    at trig[t:]."""
    vx, vz = 0.0, 0.0
    for a in range(N):
        jx, jz = _jacobian_column(trig, t, lever, a)
        vx += jx * x[N + a]
        vz += jz * x[N + a]
    px, pz = _point_position(trig, t, lever)
    return px, pz, vx, vz


@njit(cache=True, error_model="numpy")
def swing_foot(x, p):
    """Swing-foot position and velocity (x, z, vx, vz) relative to the stance foot."""
    lever = np.empty(N)
    swing_foot_lever(p, lever)
    return point_state(x, lever)


@njit(cache=True, error_model="numpy")
def torso_top(x, p):
    """Position and velocity (x, z, vx, vz) of the torso's top, where F_ext acts."""
    lever = np.empty(N)
    torso_top_lever(p, lever)
    return point_state(x, lever)


@njit(cache=True, error_model="numpy")
def hip(x, p):
    lever = np.empty(N)
    hip_lever(p, lever)
    return point_state(x, lever)


@njit(cache=True, error_model="numpy")
def com(x, p):
    """Centre of mass position and velocity (x, z, vx, vz) relative to the stance foot."""
    lever = np.empty(N)
    com_lever(p, lever)
    return point_state(x, lever)


@no_refcount
def to_ground(p, fx, fz):
    """World (x, z) components → (tangential, normal) to the slope; tangential points uphill."""
    s, c = np.sin(p[SLOPE]), np.cos(p[SLOPE])
    return c * fx + s * fz, -s * fx + c * fz


@njit(cache=True, error_model="numpy")
def swing_foot_height(x, p):
    """Distance of the swing foot above the ground line through the stance foot (the guard)."""
    return swing_foot_on_ground(x, p)[1]


@no_refcount
def swing_foot_on_ground(x, p):
    """The swing foot's position (along, above) the ground from the stance foot:
    l_f (u(θ_femur2) − u(θ_femur1)) + l_t (u(θ_tibia2) − u(θ_tibia1)) in ground axes."""
    lf, lt = p[LENGTH + FEMUR], p[LENGTH + TIBIA]
    f1, f2 = x[0] + x[4], x[1] + x[4]
    t1, t2 = f1 - x[2], f2 - x[3]
    fx = -lf * (np.sin(f2) - np.sin(f1)) - lt * (np.sin(t2) - np.sin(t1))
    fz = lf * (np.cos(f2) - np.cos(f1)) + lt * (np.cos(t2) - np.cos(t1))
    return to_ground(p, fx, fz)


@njit(cache=True, error_model="numpy")
def accelerations(x, u, p, qdd):
    """q̈ of the stance phase."""
    w = np.empty(DYN_WORK)
    _accelerations(x, u, p, w, 0)
    for a in range(N):
        qdd[a] = w[T_QDD + a]


@no_refcount
def _accelerations(x, u, p, w, o):
    """``accelerations`` into w[o + T_QDD:], with w[o:o + DYN_WORK] as scratch."""
    terms(x, p, w, o)
    D, H, F, L, qdd = o + T_D, o + T_H, o + T_F, o + T_L, o + T_QDD
    for a in range(N):                   # B u + F − H
        w[qdd + a] = w[F + a] + ((u[a] if a < N - 1 else 0.0) - w[H + a])
    cholesky(w, D, L, N)
    cholesky_solve(w, L, N, w, qdd)


@njit(cache=True, error_model="numpy")
def continuous(x, u, p, dx):
    qdd = np.empty(N)
    accelerations(x, u, p, qdd)
    for i in range(N):
        dx[i] = x[N + i]
        dx[N + i] = qdd[i]


@njit(cache=True, error_model="numpy")
def step(x, u, p, dt, out):
    """One RK4 step of ``dt`` with u held; ``out`` may alias ``x``."""
    d = 2 * N
    x0 = x.copy()
    rk4(continuous, x0, u, p, dt, 1, np.empty(d), np.empty(d), np.empty(d), np.empty(d),
        np.empty(d), out)


@njit(cache=True, error_model="numpy")
def contact_force(x, qdd, p):
    """Force of the ground on the stance foot, (tangential, normal) to the slope, given q̈.

    These are the last two rows of the 7-DOF extended model D_e q̈_e + H_e = B_e u − F_fr +
    J_topᵀ F_ext + E₁ᵀ F₁ (q_e = (q, x₁, z₁), x₁, z₁ the stance foot) with the foot pinned,
    q̈_e = (q̈, 0, 0): since every point moves with (x₁, z₁), those rows read
    m (a_com + g ẑ) = F₁ + F_ext, so F₁ = m (a_com + g ẑ) − F_ext. Joint torques and friction
    are internal and do not appear.
    """
    trig, lever = np.empty(3 * N), np.empty(N)
    link_trig(x, trig, 0)
    com_lever(p, lever)
    return _contact_force(trig, 0, qdd, lever, p)


@no_refcount
def _contact_force(trig, t, qdd, com, p):
    """``contact_force`` from θ's sines, cosines and rates at trig[t:] and the ``com_lever``."""
    ax, az = _point_acceleration(trig, t, qdd, com)
    m = total_mass(p)
    fx = m * ax - p[FORCE]
    fz = m * (az + p[GRAVITY]) - p[FORCE + 1]
    return to_ground(p, fx, fz)


@njit(cache=True, error_model="numpy")
def extended_mass_matrix(q, p, De):
    """The 7×7 inertia matrix of q_e = (q, x₁, z₁): [[D, m J_comᵀ], [m J_com, m I₂]]."""
    D = np.empty((N, N))
    mass_matrix(q, p, D)
    lever = np.empty(N)
    com_lever(p, lever)
    Jc = np.empty((2, N))
    point_jacobian(q, lever, Jc)
    m = total_mass(p)
    De[:, :] = 0.0
    for a in range(N):
        for b in range(N):
            De[a, b] = D[a, b]
        for c in range(2):
            De[a, N + c] = m * Jc[c, a]
            De[N + c, a] = m * Jc[c, a]
    De[N, N] = De[N + 1, N + 1] = m


@njit(cache=True, error_model="numpy")
def energy(x, p):
    """Kinetic plus potential energy (zero potential at the stance foot's height)."""
    q, qd = x[:N], x[N:]
    D = np.empty((N, N))
    mass_matrix(q, p, D)
    kinetic = 0.0
    for a in range(N):
        for b in range(N):
            kinetic += 0.5 * qd[a] * D[a, b] * qd[b]
    _, zc, _, _ = com(x, p)
    return kinetic + total_mass(p) * p[GRAVITY] * zc


@njit(cache=True, error_model="numpy")
def angular_momentum(x, p, ox, oz):
    """Angular momentum (counter-clockwise, like θ) about the point (ox, oz) of the stance frame."""
    A = LINK_A
    theta, thetad = np.empty(N), np.empty(N)
    absolute_angles(x[:N], theta)
    absolute_angles(x[N:], thetad)
    total = 0.0
    for i in range(N):
        cx, cz, vx, vz = 0.0, 0.0, 0.0, 0.0
        for k in range(N):
            s, c = np.sin(theta[k]), np.cos(theta[k])
            cx -= p[A + N * i + k] * s
            cz += p[A + N * i + k] * c
            vx -= p[A + N * i + k] * c * thetad[k]
            vz -= p[A + N * i + k] * s * thetad[k]
        total += (p[MASS + KIND[i]] * ((cx - ox) * vz - (cz - oz) * vx)
                  + p[INERTIA + KIND[i]] * thetad[i])
    return total
