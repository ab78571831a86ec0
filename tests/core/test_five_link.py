"""The five-link biped of Morimoto et al. (2003): dynamics against MuJoCo and an independent
NumPy reference, energy, the impact map and the PD walking controller."""

import numpy as np
import pytest

from core.ddp.derivatives import jacobian
from core.ddp.numpy_reference import five_link_step
from core.models import five_link as fl
from core.models.five_link import walker
from core.models.five_link.dynamics import angular_momentum, foot_lever, point_jacobian
from core.models.five_link.impact import impact_extended

P = fl.params()


def _random_state(rng, spread=0.6, speed=1.5):
    return np.concatenate([rng.uniform(-spread, spread, 5), rng.uniform(-speed, speed, 5)])


def test_params_validation():
    assert P.shape == (25,)
    assert fl.params(friction=(0.05, 0.01, 0.01, 0.05))[21] == 0.05
    for bad, message in (({"masses": (0.05, 0.43, -1.0, 0.43, 0.05)}, "masses"),
                         ({"lengths": (0.2, 0.2, 0.0, 0.2, 0.2)}, "lengths"),
                         ({"inertias": (1.0, 1.0, np.nan, 1.0, 1.0)}, "inertias"),
                         ({"friction": (0.0, -0.1, 0.0, 0.0)}, "friction"),
                         ({"friction": (0.0, 0.0)}, "friction"),
                         ({"gravity": np.inf}, "gravity")):
        with pytest.raises(ValueError, match=message):
            fl.params(**bad)


def test_accelerations_match_mujoco():
    mujoco = pytest.importorskip("mujoco")
    p = fl.params(friction=(0.05, 0.01, 0.03, 0.15))
    model = mujoco.MjModel.from_xml_string(fl.mjcf(p))
    data = mujoco.MjData(model)
    assert model.nq == model.nv == 5 and model.nu == 4
    assert np.all(model.dof_armature == 0) and np.all(model.dof_frictionloss == 0)
    np.testing.assert_array_equal(model.dof_damping, [0.0, 0.05, 0.01, 0.03, 0.15])
    np.testing.assert_array_equal(model.body_mass[1:], P[0:5])
    np.testing.assert_array_equal(model.body_inertia[1:, 1], P[10:15])
    np.testing.assert_array_equal(model.body_ipos[1:, 2], [0.1, 0.1, 0.005, -0.1, -0.1])
    np.testing.assert_array_equal(model.body_pos[1:, 2], [0.0, 0.2, 0.2, 0.0, -0.2])
    np.testing.assert_array_equal(model.body_quat[1:], [[1, 0, 0, 0]] * 5)
    np.testing.assert_array_equal(model.body_iquat[1:], [[1, 0, 0, 0]] * 5)
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(20):
        x = _random_state(rng, spread=1.0)
        u, w = rng.uniform(-1, 1, 4), rng.uniform(-0.5, 0.5, 5)
        data.qpos[:], data.qvel[:], data.ctrl[:], data.qfrc_applied[:] = x[:5], x[5:], u, w
        mujoco.mj_forward(model, data)
        qdd = np.empty(5)
        fl.accelerations(x, u, w, p, qdd)
        worst = max(worst, np.max(np.abs(qdd - data.qacc)) / np.max(np.abs(data.qacc)))
        foot = fl.swing_foot(x, p)
        site = data.site_xpos[0]
        np.testing.assert_allclose(foot[:2], site[[0, 2]], atol=1e-12)
    assert worst <= 1e-8


def test_passive_energy_is_conserved():
    x = np.array([0.1, -0.2, 0.1, 0.2, 0.3, 0.8, -0.5, 0.4, 0.6, -0.7])
    zero_u, zero_w = np.zeros(4), np.zeros(5)
    e0 = fl.energy(x, P)
    for _ in range(10000):                 # 0.5 s; the shanks' 1.75e-4 kg·m² make it stiff
        fl.step(x, zero_u, zero_w, P, 5e-5, x)
    assert abs(fl.energy(x, P) - e0) / abs(e0) < 1e-8


def test_step_and_jacobians_match_a_complex_step_reference():
    p = fl.params(friction=(0.05, 0.01, 0.01, 0.05))
    rng = np.random.default_rng(11)
    for dt in (0.001, 0.01):
        x = _random_state(rng)
        u, w = rng.uniform(-0.3, 0.3, 4), rng.uniform(-0.1, 0.1, 5)
        out = np.empty(10)
        fl.step(x, u, w, p, dt, out)
        np.testing.assert_allclose(out, five_link_step(x, u, w, p, dt), rtol=0, atol=1e-12)
        jac = np.empty((10, 19))
        jacobian(fl.step, np.concatenate([x, u, w]), 10, 4, p, dt, jac, np.empty(19), np.empty(10),
                 np.empty(10))
        exact = np.empty((10, 19))
        fl.jacobian(x, u, w, p, dt, exact)
        h = 1e-30
        for which, offset, size in ((0, 0, 10), (1, 10, 4), (2, 14, 5)):
            for j in range(size):
                args = [x.astype(complex), u.astype(complex), w.astype(complex)]
                args[which][j] += 1j * h
                column = five_link_step(*args, p, dt).imag / h
                scale = 1 + np.max(np.abs(column))
                # central differences to their own error; the analytic F_v to rounding
                np.testing.assert_allclose(jac[:, offset + j], column, rtol=1e-6,
                                           atol=1e-7 * scale)
                np.testing.assert_allclose(exact[:, offset + j], column, rtol=0,
                                           atol=1e-11 * scale)
        without_w = np.empty((10, 14))          # standard DDP: no disturbance columns
        fl.jacobian(x, u, np.zeros(0), p, dt, without_w)
        w_free = np.empty((10, 19))
        fl.jacobian(x, u, np.zeros(5), p, dt, w_free)
        np.testing.assert_allclose(without_w, w_free[:, :14], rtol=0, atol=1e-13)


def _strike_state(rng):
    """A heel-strike-like state: swing foot in front of the stance foot, moving down."""
    while True:
        x = np.array([-0.25, -0.1, 0.3, -0.45, 0.25, 1.2, 0.3, -0.5, 1.5, -0.8])
        x += np.concatenate([rng.uniform(-0.05, 0.05, 5), rng.uniform(-0.3, 0.3, 5)])
        fx, fz, vx, vz = fl.swing_foot(x, P)
        if fx > 0.05 and vz < 0:
            return x


def test_impact_map():
    rng = np.random.default_rng(5)
    for _ in range(10):
        x = _strike_state(rng)
        fx, fz, _, _ = fl.swing_foot(x, P)
        sol = np.empty(9)
        impact_extended(x, P, sol)
        jac = np.empty((2, 5))
        point_jacobian(x[:5], P, foot_lever(P), jac)
        # the new stance foot stops dead: its velocity is J_foot q̇⁺ + ṗ⁺ = 0
        np.testing.assert_allclose(jac @ sol[:5] + sol[5:7], 0.0, atol=1e-12)
        post = np.empty(10)
        impulse = fl.impact(x, P, post)
        np.testing.assert_allclose(impulse, sol[7:9])
        np.testing.assert_allclose(fl.swing_foot(post, P)[:2], (-fx, -fz), atol=1e-12)
        # angular momentum about the impact point is conserved (the impulse acts there)
        before = angular_momentum(x, P, fx, fz)
        after = angular_momentum(post, P, 0.0, 0.0)
        assert abs(after - before) <= 1e-12 * max(1.0, abs(before))
        twice = np.empty(10)
        fl.relabel(post, twice)
        np.testing.assert_allclose(twice[:5], x[:5], atol=1e-14)
        fl.relabel(twice, twice)
        np.testing.assert_allclose(twice, post, atol=1e-14)


@pytest.fixture(scope="module")
def gait():
    return walker.walk(P, steps=100, dt=0.001)


def test_pd_walker_walks_100_steps_at_about_0_4_m_per_s(gait):
    assert gait["steps"] == 100 and not gait["fell"]
    assert 0.3 <= gait["speed"] <= 0.5
    durations = gait["step_durations"]
    assert durations[10:].std() < 2e-3          # a limit cycle after the first steps
    costs = gait["step_costs"]                  # (1/N) Σ‖u‖² over each step, (N·m)²
    assert np.all(np.isfinite(costs)) and 0.0 < costs.mean() < 0.3
    print(f"PD walker: {gait['speed']:.3f} m/s, step {durations[-1]:.4f} s, "
          f"{gait['step_lengths'][-1]:.4f} m, cost {costs.mean():.4f} (N·m)² per step")


def test_pd_walker_strikes_are_located_on_the_ground(gait):
    for k, length in zip(gait["strike_samples"], gait["step_lengths"]):
        after = gait["states"][k]            # the first sample of a step: just after a strike
        fx, fz, _, vz = fl.swing_foot(after, P)
        assert abs(fz) < 1e-9 and abs(fx + length) < 1e-12
        assert vz >= 0.0                        # the old stance foot lifts off
        assert fl.hip(after, P)[1] > walker.HIP_MIN
    np.testing.assert_allclose(np.diff(gait["stance_foot"][gait["strike_samples"]]),
                               gait["step_lengths"][1:])


@pytest.mark.parametrize("dt", [0.002, 0.005])
def test_pd_walker_walks_with_coarser_servo_steps(dt):
    result = walker.walk(P, steps=30, dt=dt)
    assert result["steps"] == 30 and 0.3 <= result["speed"] <= 0.5


def test_pd_walker_copes_with_the_base_joint_friction():
    # paper Table III, base level: μ1 = μ4 = 0.05 (knees), μ2 = μ3 = 0.01 (hips)
    result = walker.walk(P, steps=100, friction=(0.05, 0.01, 0.01, 0.05))
    assert result["steps"] == 100 and not result["fell"]


def test_pd_walker_reports_a_fall():
    result = walker.walk(P, steps=20, x0=walker.initial_state(P, speed=0.5))
    assert result["fell"] and result["steps"] < 20


def test_a_friction_too_stiff_for_the_step_is_a_fall_not_a_walk_of_nan_states():
    # the RK4 step leaves the finite numbers at once; before, the walk went on for
    # MAX_STEP_TIME (750 samples) of NaN states, since NaN < HIP_MIN is false
    result = walker.walk(P, steps=10, dt=0.002, friction=(1e9,) * 4)
    assert result["fell"] and result["steps"] == 0
    assert len(result["states"]) == 1 and np.all(np.isfinite(result["states"]))
