"""RABBIT's HZD controller (Anjidani et al. 2017, Sec. 3): Bezier basis, exact feedback
linearisation, the hybrid-zero-dynamics statistics and the walk's strike detection."""

from math import comb

import numpy as np
import pytest

from core.integration import rk4
from core.models import rabbit as rb
from core.models.rabbit import hzd
from core.models.rabbit import walk as W
from core.models.rabbit.bezier import basis, elevate
from core.models.rabbit.zero_dynamics import (TABLE, impact_ratio, integrand, statistics,
                                              surface, table)
from core.pi2.scenarios import INITIAL_STATE, INITIAL_THETA, Z_MINUS, Z_PLUS

P = rb.params()
WORK = np.empty(hzd.WORK)


def _basis(L, s):
    w = np.full(3 * (L + 1) + 2, np.nan)     # offset 1, with a guard number at each end
    basis(L, s, w, 1)
    assert np.isnan(w[0]) and np.isnan(w[-1])
    return w[1:L + 2], w[L + 2:2 * L + 3], w[2 * L + 3:3 * L + 4]


@pytest.mark.parametrize("L", [1, 3, 6])
def test_bezier_basis_and_its_derivatives(L):
    h = 1e-5
    for s in (-0.4, 0.0, 0.3, 0.8, 1.0, 1.5):
        g, dg, ddg = _basis(L, s)
        ref = np.array([comb(L, m) * s**m * (1 - s)**(L - m) for m in range(L + 1)])
        np.testing.assert_allclose(g, ref, atol=1e-14)
        np.testing.assert_allclose(dg, (_basis(L, s + h)[0] - _basis(L, s - h)[0]) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(ddg, (_basis(L, s + h)[1] - _basis(L, s - h)[1]) / (2 * h), atol=1e-6)


def test_degree_elevation_keeps_the_polynomials():
    theta6 = elevate(INITIAL_THETA, 6)
    assert theta6.shape == (4, 7)
    for s in np.linspace(-0.2, 1.2, 9):
        np.testing.assert_allclose(theta6 @ _basis(6, s)[0], INITIAL_THETA @ _basis(3, s)[0], atol=1e-13)
    with pytest.raises(ValueError, match="lower"):
        elevate(INITIAL_THETA, 2)


def _outputs(x, ctrl):
    z, zd, s = hzd.phase(x, ctrl)
    w = np.empty(3 * 4 + 3 * 21)
    hzd.desired(ctrl, s, w, 0)
    h, h1 = w[0:4], w[4:8]
    return x[:4] - h, x[5:9] - h1 * zd


def _near_gait(rng):
    x = INITIAL_STATE.copy()
    x[:5] += rng.uniform(-0.05, 0.05, 5)
    x[5:] += rng.uniform(-0.5, 0.5, 5)
    return x


def test_feedback_linearisation_makes_the_outputs_a_pd_system():
    """ÿ = −K_P y − K_D ẏ, with ÿ from a finite difference of ẏ along the plant's ẋ."""
    rng = np.random.default_rng(3)
    p = rb.params(slope=0.2, external_force=(-30, -100))
    ctrl = hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, p, True)
    for _ in range(10):
        x = _near_gait(rng)
        u, qdd = np.empty(4), np.empty(5)
        assert hzd.evaluate(x, ctrl, p, u, qdd, WORK) > hzd.SINGULAR
        plant = np.empty(5)
        rb.accelerations(x, u, p, plant)
        np.testing.assert_allclose(qdd, plant, rtol=1e-10, atol=1e-9)
        y, yd = _outputs(x, ctrl)
        eps = 1e-6
        xd = np.concatenate([x[5:], plant])
        ydd = (_outputs(x + eps * xd, ctrl)[1] - _outputs(x - eps * xd, ctrl)[1]) / (2 * eps)
        np.testing.assert_allclose(ydd, -500 * y - 50 * yd, rtol=1e-5, atol=1e-4)


def test_saturation_and_a_wrong_controller_model():
    rng = np.random.default_rng(4)
    truth = rb.params()
    wrong = rb.params(masses=(16.8, 4.08, 1.92))
    limited = hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, truth, True, torque_limit=20.0)
    mismatched = hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, wrong, False)
    x = _near_gait(rng)
    u, qdd = np.empty(4), np.empty(5)
    hzd.evaluate(x, limited, truth, u, qdd, WORK)
    assert np.all(np.abs(u) <= 20.0) and np.any(np.abs(u) == 20.0)
    plant = np.empty(5)
    rb.accelerations(x, u, truth, plant)
    np.testing.assert_allclose(qdd, plant, rtol=1e-10, atol=1e-9)
    predicted = np.empty(5)
    hzd.control(x, mismatched, u, predicted, WORK)
    hzd.evaluate(x, mismatched, truth, u, qdd, WORK)
    rb.accelerations(x, u, truth, plant)
    np.testing.assert_allclose(qdd, plant, rtol=1e-12)
    with pytest.raises(ValueError, match="params"):       # a raw vector without its link constants
        hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, truth[:24], True)
    assert np.abs(predicted - plant).max() > 1e-3      # the wrong model predicts wrongly


def _sigma(x, p):
    D = np.empty((5, 5))
    rb.mass_matrix(x[:5], p, D)
    return D[4] @ x[5:]


def _fine_v_zero(ctrl, p, lo, hi, n=4001):
    """V_zero on a fine grid by the trapezoid rule, the reference for the kernel's table."""
    zs = np.linspace(lo, hi, n)
    f = np.array([integrand(ctrl, p, z) for z in zs])
    return zs, -np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(zs))])


@pytest.mark.parametrize("force", [(0.0, 0.0), (-30.0, -100.0)])
def test_zero_dynamics_energy_is_conserved_along_the_surface(force):
    """On the constraint surface ½σ² + V_zero(z) is constant: checked against the full closed
    loop started on the surface; the kernel's coarse table agrees with a fine integral."""
    p = rb.params(viscous=(0, 0, 0, 0), coulomb=(0, 0, 0, 0), external_force=force)
    ctrl = hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, p, True)
    zs, V = np.empty(TABLE), np.empty(TABLE)
    table(ctrl, p, zs, V)
    fine_z, fine_v = _fine_v_zero(ctrl, p, zs[0], zs[-1])
    scale = np.abs(V).max()
    assert np.abs(np.interp(zs, fine_z, fine_v) - V).max() < 1e-5 * scale
    x = np.empty(10)
    z0 = Z_PLUS + 0.1 * (Z_MINUS - Z_PLUS)
    surface(ctrl, z0, x[:5], x[5:])
    x[5:] *= 1.5                                    # ż = 1.5 rad/s
    work = [np.empty(10) for _ in range(5)]
    out = np.empty(10)
    energy = []
    for _ in range(150):
        energy.append(0.5 * _sigma(x, p) ** 2 + np.interp(hzd.C @ x[:5], fine_z, fine_v))
        rk4(hzd.closed_loop, x, (ctrl, WORK), p, 1e-3, 1, *work, out)
        x[:] = out
    spread = np.ptp(energy) / (0.5 * _sigma(x, p) ** 2)
    print(f"zero-dynamics energy spread over 0.15 s: {spread:.1e}")
    assert spread < 1e-6
    assert abs(hzd.C @ x[:5] - z0) > 0.1            # it moved along the step


def test_strike_statistics_match_the_impact_map():
    """δ² is (σ⁺/σ⁻)² of the impact map applied to the surface state; CR combines it with
    V_zero as Westervelt et al. define it."""
    ctrl = hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, P, True)
    zs, V = np.empty(TABLE), np.empty(TABLE)
    table(ctrl, P, zs, V)
    z_minus = Z_PLUS + 0.85 * (Z_MINUS - Z_PLUS)
    x = np.empty(10)
    surface(ctrl, z_minus, x[:5], x[5:])
    post = np.empty(10)
    rb.impact(x, P, post)
    delta = impact_ratio(ctrl, P, z_minus)
    np.testing.assert_allclose(delta, _sigma(post, P) / _sigma(x, P), rtol=1e-12)
    z_plus = hzd.C @ post[:5]
    out = np.empty(4)
    statistics(ctrl, P, zs, V, z_plus, z_minus, out)
    d2, v_minus, v_max, cr = out
    np.testing.assert_allclose(d2, delta ** 2, rtol=1e-12)
    np.testing.assert_allclose(v_minus, np.interp(z_minus, zs, V) - np.interp(z_plus, zs, V), rtol=1e-9)
    inside = (zs > min(z_plus, z_minus)) & (zs < max(z_plus, z_minus))
    assert v_max == pytest.approx(max(0.0, v_minus, (V[inside] - np.interp(z_plus, zs, V)).max()), rel=1e-12)
    np.testing.assert_allclose(cr, v_minus * d2 / (1 - d2) + v_max, rtol=1e-12)


def test_walk_detects_the_strike_and_swaps_the_legs():
    ctrl = hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, P, True)
    n = 60
    states, samples, impacts = np.zeros((n + 1, 10)), np.zeros((n, W.SAMPLE_SIZE)), np.zeros((4, W.IMPACT_SIZE))
    done, n_imp, outcome = W.walk(INITIAL_STATE, ctrl, P, 0.01, 1e-4, np.inf, 0.5, 4, states, samples, impacts)
    assert n_imp >= 1, (done, outcome)
    strike = impacts[0]
    pre_sample = int(strike[W.I_SAMPLE])
    # the strike lies inside its sample interval, and the leg swap happened there
    assert pre_sample * 0.01 < strike[W.I_TIME] <= (pre_sample + 1) * 0.01
    post = strike[W.I_POST:W.I_POST + 10]
    np.testing.assert_allclose(rb.swing_foot(post, P)[:2], -np.array(rb.swing_foot(
        np.concatenate([post[[1, 0, 3, 2, 4]], np.zeros(5)]), P)[:2]), atol=1e-12)
    assert strike[W.I_LENGTH] == pytest.approx(np.hypot(*rb.swing_foot(post, P)[:2]), rel=1e-12)
    assert strike[W.I_FN] > 0                          # the ground pushes the striking foot
    assert np.all(np.abs(samples[:done, :4]) > 0)


def _first_sample_outcome(x, ctrl):
    states, samples, impacts = np.zeros((2, 10)), np.zeros((1, W.SAMPLE_SIZE)), np.zeros((4, W.IMPACT_SIZE))
    return W.walk(x, ctrl, P, 0.01, 1e-4, np.inf, 0.5, 4, states, samples, impacts)[2]


def test_walking_backwards_is_the_hip_moving_backwards():
    """Just after eq. (A.1)'s strike at s = 1 the new stance knee turns z back (ż < 0) while
    the hip still moves forward: the walk goes on. The same state moving the other way has
    walked backwards."""
    ctrl = hzd.pack(INITIAL_THETA, Z_PLUS, Z_MINUS, P, True)
    x = np.empty(10)
    surface(ctrl, Z_MINUS, x[:5], x[5:])
    x[5:] *= 1.6                                     # ż⁻ = 1.6 rad/s
    post = np.empty(10)
    rb.impact(x, P, post)
    assert hzd.C @ post[5:] < 0 < rb.hip(post, P)[2]
    assert _first_sample_outcome(post, ctrl) == W.RAN
    post[5:] *= -1
    assert _first_sample_outcome(post, ctrl) == W.BACKWARDS


@pytest.mark.parametrize("error, limit", [(False, np.inf), (True, np.inf), (False, 40.0)])
def test_kernels_match_the_numpy_reference(error, limit):
    """The controller's torques, the closed loop's ẋ and one held-torque walk sample against
    core/pi2/numpy_reference.py (complex-step Christoffel terms, an explicit decoupling matrix)."""
    from core.pi2 import numpy_reference as R

    rng = np.random.default_rng(11)
    plant = rb.params(slope=0.1, external_force=(-30.0, -100.0))
    # the wrong model changes the links' geometry too, so the link constants params() derives
    # for it are checked against the reference's own
    model = rb.params(slope=0.1, external_force=(-30.0, -100.0), masses=(16.8, 4.08, 1.92),
                      lengths=(0.6363, 0.404, 0.404), coms=(0.216, 0.121, 0.216)) if error else plant
    theta = elevate(INITIAL_THETA, 6) + rng.normal(0, 0.02, (4, 7))
    ctrl = hzd.pack(theta, Z_PLUS, Z_MINUS, model, not error, torque_limit=limit)
    for _ in range(4):
        x = _near_gait(rng)
        u, qdd = np.empty(4), np.empty(5)
        hzd.evaluate(x, ctrl, plant, u, qdd, WORK)
        ref_u = R.torques(x, theta, Z_PLUS, Z_MINUS, model, limit=limit)
        np.testing.assert_allclose(u, ref_u, rtol=1e-9, atol=1e-8)
        dx = np.empty(10)
        hzd.closed_loop(x, (ctrl, WORK), plant, dx)
        np.testing.assert_allclose(dx, R.closed_loop(x, theta, Z_PLUS, Z_MINUS, plant, model, limit=limit),
                                   rtol=1e-9, atol=1e-8)
    states, samples, impacts = np.zeros((2, 10)), np.zeros((1, W.SAMPLE_SIZE)), np.zeros((1, W.IMPACT_SIZE))
    x = INITIAL_STATE.copy()
    W.walk(x, ctrl, plant, 0.01, 0.001, np.inf, 0.0, 1, states, samples, impacts)
    u = R.torques(x, theta, Z_PLUS, Z_MINUS, model, limit=limit)
    np.testing.assert_allclose(samples[0, :4], u, rtol=1e-9, atol=1e-8)
    np.testing.assert_allclose(states[1], R.rk4_held(x, u, 0.01, plant), rtol=1e-9, atol=1e-9)
