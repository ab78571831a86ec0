"""RABBIT (Anjidani et al. 2017, Appendix A): stance dynamics, contact force and the 7-DOF
extended model against MuJoCo, energy, the impact map and the parameter checks."""

import numpy as np
import pytest

from core.models import rabbit as rb
from core.models.rabbit.dynamics import to_ground
from core.models.rabbit.mjcf import QPOS_FROM_Q as P
from core.models.rabbit.params import SIZE

TABLE_A1 = rb.params()
# the paper's initial state (Appendix A) and the last coefficients of Θ, eq. (A.1)
X0 = np.array([3.2741, 3.4364, 0.1701, 0.6643, -0.012, -1.5344, 2.0201, -0.2029, 0.0244, 0.0])
THETA_END = np.array([2.947, 3.445, 0.115, 0.2013])


def _random_state(rng, spread=0.7, speed=2.0):
    q = np.array([np.pi, np.pi, 0.3, 0.3, 0.0]) + rng.uniform(-spread, spread, 5)
    return np.concatenate([q, rng.uniform(-speed, speed, 5)])


def _apply_top_force(mujoco, model, data, force):
    """F_ext at the torso top as MuJoCo's body wrench at the torso's centre of mass."""
    torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    top = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "torso_top")
    mujoco.mj_kinematics(model, data)
    f = np.array([force[0], 0.0, force[1]])
    data.xfrc_applied[:] = 0.0
    data.xfrc_applied[torso, :3] = f
    data.xfrc_applied[torso, 3:] = np.cross(data.site_xpos[top] - data.xipos[torso], f)


def test_params_defaults_and_validation():
    p = TABLE_A1
    assert p.shape == (SIZE,)
    np.testing.assert_array_equal(p[:12], [12, 6.8, 3.2, 1.33, 0.47, 0.2, 0.63, 0.4, 0.4,
                                           0.24, 0.11, 0.24])
    np.testing.assert_array_equal(p[13:21], [16.5, 16.5, 5.48, 5.48, 15, 15, 8.84, 8.84])
    q = rb.params(slope=np.radians(18), external_force=(-30, -100), masses=(16.8, 4.08, 1.92))
    assert q[21] == pytest.approx(np.radians(18)) and tuple(q[22:24]) == (-30, -100)
    assert q[0] == 16.8
    for bad, message in (({"masses": (12.0, -6.8, 3.2)}, "masses"),
                         ({"inertias": (1.33, 0.0, 0.2)}, "inertias"),
                         ({"lengths": (0.63, 0.4, np.nan)}, "lengths"),
                         ({"coms": (0.24, 0.5, 0.24)}, "coms"),
                         ({"gravity": -9.81}, "gravity"),
                         ({"viscous": (16.5, 16.5, -1.0, 5.48)}, "viscous"),
                         ({"coulomb": (15.0, 15.0)}, "coulomb"),
                         ({"slope": np.pi / 2}, "slope"),
                         ({"external_force": (np.inf, 0.0)}, "external_force"),
                         ({"torso_mass": 12.0}, "unknown")):
        with pytest.raises(ValueError, match=message):
            rb.params(**bad)


def test_dynamics_match_mujoco():
    """D q̈ + H = B u − F_v q̇ + J_topᵀ F_ext against MuJoCo's (Coulomb friction off: MuJoCo
    has no F_s sgn(q̇))."""
    mujoco = pytest.importorskip("mujoco")
    force = (-30.0, -100.0)
    p = rb.params(coulomb=(0, 0, 0, 0), external_force=force)
    model = mujoco.MjModel.from_xml_string(rb.mjcf(p, damping=True))
    data = mujoco.MjData(model)
    assert model.nq == model.nv == 5 and model.nu == 4
    np.testing.assert_array_equal(model.dof_damping, [0.0, 5.48, 16.5, 16.5, 5.48])
    np.testing.assert_array_equal(model.body_mass[1:], [3.2, 6.8, 12.0, 6.8, 3.2])
    foot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "swing_foot")
    top = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "torso_top")
    rng = np.random.default_rng(7)
    worst = {"qacc": 0.0, "D": 0.0, "H": 0.0, "force": 0.0}
    for _ in range(20):
        x = _random_state(rng)
        u = rng.uniform(-150, 150, 4)
        q, qd = x[:5], x[5:]
        data.qpos[:], data.qvel[:], data.ctrl[:] = P @ q, P @ qd, u
        _apply_top_force(mujoco, model, data, force)
        mujoco.mj_forward(model, data)
        mujoco.mj_rnePostConstraint(model, data)
        qdd = np.empty(5)
        rb.accelerations(x, u, p, qdd)
        worst["qacc"] = max(worst["qacc"],
                            np.max(np.abs(P @ qdd - data.qacc)) / np.max(np.abs(data.qacc)))
        full = np.zeros((5, 5))
        mujoco.mj_fullM(model, full, data.qM)
        D, H = np.empty((5, 5)), np.empty(5)
        rb.mass_matrix(q, p, D)
        rb.bias(q, qd, p, H)
        worst["D"] = max(worst["D"], np.max(np.abs(D - P.T @ full @ P)) / np.max(np.abs(D)))
        mj_bias = P.T @ data.qfrc_bias           # the same covector in q
        worst["H"] = max(worst["H"], np.max(np.abs(H - mj_bias)) / np.max(np.abs(mj_bias)))
        # the ground's force on the stance tibia is its interaction force with the world
        ground = data.cfrc_int[1][[3, 5]]
        ft, fn = rb.contact_force(x, qdd, p)
        worst["force"] = max(worst["force"],
                             np.max(np.abs(np.array([ft, fn]) - ground)) / np.max(np.abs(ground)))
        np.testing.assert_allclose(rb.swing_foot(x, p)[:2], data.site_xpos[foot][[0, 2]],
                                   atol=1e-12)
        np.testing.assert_allclose(rb.torso_top(x, p)[:2], data.site_xpos[top][[0, 2]],
                                   atol=1e-12)
    print("relative errors against MuJoCo:", {k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst.values()) <= 1e-8


def test_extended_model_matches_mujoco():
    """The 7-DOF inertia matrix of the impact map against MuJoCo's with x, z slides at the foot."""
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(rb.mjcf(TABLE_A1, floating=True))
    data = mujoco.MjData(model)
    assert model.nq == 7
    Pe = np.zeros((7, 7))                # qpos = (x₁, z₁, P q), q_e = (q, x₁, z₁)
    Pe[0, 5] = Pe[1, 6] = 1.0
    Pe[2:, :5] = P
    rng = np.random.default_rng(8)
    worst = 0.0
    for _ in range(20):
        x = _random_state(rng)
        data.qpos[:] = Pe @ np.concatenate([x[:5], rng.uniform(-1, 1, 2)])
        mujoco.mj_forward(model, data)
        full = np.zeros((7, 7))
        mujoco.mj_fullM(model, full, data.qM)
        De = np.empty((7, 7))
        rb.extended_mass_matrix(x[:5], TABLE_A1, De)
        worst = max(worst, np.max(np.abs(De - Pe.T @ full @ Pe)) / np.max(np.abs(De)))
    assert worst <= 1e-12


def test_mass_matrix_is_symmetric_positive_definite_and_cyclic_in_q5():
    rng = np.random.default_rng(9)
    for _ in range(20):
        x = _random_state(rng, spread=2.0)
        D = np.empty((5, 5))
        rb.mass_matrix(x[:5], TABLE_A1, D)
        np.testing.assert_allclose(D, D.T, rtol=0, atol=1e-14 * np.abs(D).max())
        assert np.linalg.eigvalsh(D).min() > 1e-3
        turned = x[:5] + np.array([0, 0, 0, 0, 1.3])
        D2 = np.empty((5, 5))
        rb.mass_matrix(turned, TABLE_A1, D2)
        np.testing.assert_allclose(D2, D, rtol=0, atol=1e-12)


def test_coulomb_friction_opposes_the_joint_velocities():
    x = X0.copy()
    u = np.zeros(4)
    plain, rubbing = np.empty(5), np.empty(5)
    rb.accelerations(x, u, rb.params(viscous=(0, 0, 0, 0), coulomb=(0, 0, 0, 0)), plain)
    p = rb.params(viscous=(0, 0, 0, 0))
    rb.accelerations(x, u, p, rubbing)
    D = np.empty((5, 5))
    rb.mass_matrix(x[:5], p, D)
    np.testing.assert_allclose(D @ (rubbing - plain),
                               np.append(-p[17:21] * np.sign(x[5:9]), 0.0), atol=1e-9)


def test_passive_energy_is_conserved():
    p = rb.params(viscous=(0, 0, 0, 0), coulomb=(0, 0, 0, 0))
    x = X0.copy()
    e0 = rb.energy(x, p)
    zero = np.zeros(4)
    for _ in range(2000):                      # 0.4 s of the passive robot falling about
        rb.step(x, zero, p, 2e-4, x)
    drift = abs(rb.energy(x, p) - e0) / abs(e0)
    print(f"passive energy drift over 0.4 s: {drift:.1e}")
    assert drift < 1e-9
    assert np.max(np.abs(x[5:] - X0[5:])) > 1.0      # it did move


def _strike_state(p, rng):
    """A pre-impact state: Θ's last coefficients, the torso tilted until the swing foot is on
    the ground, velocities that move the swing foot into the ground."""
    q = np.append(THETA_END, 0.0)

    def height(torso):
        q[4] = torso
        return rb.swing_foot_height(np.concatenate([q, np.zeros(5)]), p)

    grid = np.linspace(-0.8, 0.8, 161)
    signs = np.sign([height(t) for t in grid])
    i = int(np.flatnonzero(signs[:-1] != signs[1:])[0])
    lo, hi = grid[i], grid[i + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.sign(height(mid)) == signs[i] else (lo, mid)
    q[4] = 0.5 * (lo + hi)
    while True:
        x = np.concatenate([q, np.array([-1.5, 2.0, -0.2, 0.0, 0.0]) + rng.uniform(-1, 1, 5)])
        _, _, vx, vz = rb.swing_foot(x, p)
        if to_ground(p, vx, vz)[1] < -0.2:
            return x


@pytest.mark.parametrize("slope", [0.0, np.radians(18), np.radians(-18)])
def test_impact_map(slope):
    p = rb.params(slope=slope)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(10):
        x = _strike_state(p, rng)
        fx, fz, _, _ = rb.swing_foot(x, p)
        assert abs(rb.swing_foot_height(x, p)) < 1e-12
        sol = np.empty(9)
        rb.impact_extended(x, p, sol)
        post = np.empty(10)
        ft, fn, vt, vn = rb.impact(x, p, post)
        # the new stance foot stops dead, the old one leaves with the velocity the map returns
        unlabelled = np.concatenate([x[:5], sol[:5]])
        np.testing.assert_allclose(rb.swing_foot(unlabelled, p)[2:] + sol[5:7], 0.0, atol=1e-12)
        np.testing.assert_allclose(rb.swing_foot(post, p)[2:], sol[5:7], atol=1e-12)
        c, s = np.cos(slope), np.sin(slope)
        np.testing.assert_allclose((vt, vn), (c * sol[5] + s * sol[6], -s * sol[5] + c * sol[6]))
        np.testing.assert_allclose((ft, fn), (c * sol[7] + s * sol[8], -s * sol[7] + c * sol[8]))
        # the impulse balance: the momentum changes by the impulse, the angular momentum
        # about the impact point not at all
        vc_before = np.array(rb.com(x, p)[2:])
        vc_after = np.array(rb.com(unlabelled, p)[2:]) + sol[5:7]   # the old foot moves too
        np.testing.assert_allclose(32.0 * (vc_after - vc_before), sol[7:9], atol=1e-10)
        before = rb.angular_momentum(x, p, fx, fz)
        after = rb.angular_momentum(post, p, 0.0, 0.0)
        worst = max(worst, abs(after - before) / max(1.0, abs(before)))
        assert abs(rb.angular_momentum(x, p, 0.0, 0.0) - before) > 1e-3   # the point matters
        # relabelling: the old stance foot is where the swing foot is seen from the new one
        np.testing.assert_allclose(rb.swing_foot(post, p)[:2], (-fx, -fz), atol=1e-12)
        np.testing.assert_array_equal(post[:5], x[[1, 0, 3, 2, 4]])
        twice = np.empty(10)
        rb.relabel(post, twice)
        np.testing.assert_array_equal(twice[:5], x[:5])
        rb.relabel(twice, twice)
        np.testing.assert_array_equal(twice, post)
    print(f"slope {np.degrees(slope):.0f}°: angular momentum about the impact point changes "
          f"by {worst:.1e} (relative)")
    assert worst <= 1e-12
