"""The bipedal spring-mass model's kernels against NumPy and a tight scipy integration."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from core.models import smm

M, L0, G, K = 80.0, 1.0, 9.81, 15000.0
P = smm.params(mass=M, leg_length=L0, gravity=G)


def _reference_accel(s, feet, k, b=0.0):
    """Eq. 3.1 in matrix form, F_i = k_i (l0 − l_i) + b (l0 − l_i) l̇_i."""
    dx = s[0] - np.asarray(feet, dtype=float)
    lengths = np.hypot(dx, s[1])
    rates = (dx * s[2] + s[1] * s[3]) / lengths
    forces = np.asarray(k) * (L0 - lengths) + b * (L0 - lengths) * rates
    jac = np.vstack([dx / lengths, s[1] / lengths])
    return jac @ forces / M - np.array([0.0, G])


def _walking_start():
    """Single support on a foot behind the mass, before the swing leg lands (thesis Fig. 3.1)."""
    s, feet = np.empty(4), np.empty(2)
    assert smm.decode(smm.SINGLE, np.array([np.radians(95.0), 0.98, 1.1, 0.05]), P, s, feet)
    return s, feet


def _reference_walk(s0, foot, alpha):
    """single → touchdown → double → trailing takeoff → single → takeoff.

    Returns the event times, the states at them and ``at(t) -> (state, stance feet)``.
    """
    def rhs(feet):
        def f(_, s):
            return [s[2], s[3], *_reference_accel(s, feet, [K] * len(feet))]
        return f

    def takeoff(foot_x):
        def g(_, s):
            return (s[0] - foot_x) ** 2 + s[1] ** 2 - L0 ** 2
        g.terminal, g.direction = True, 1
        return g

    def touchdown(_, s):
        return L0 * np.sin(alpha) - s[1]
    touchdown.terminal, touchdown.direction = True, 1

    opts = dict(method="DOP853", rtol=1e-12, atol=1e-13)
    times, states, t, s, segments = [], [], 0.0, s0, []
    legs, events = [foot], [touchdown]
    for _ in range(3):
        sol = solve_ivp(rhs(legs), (t, t + 2.0), s, events=events, dense_output=True, **opts)
        segments.append((t, sol.sol, list(legs)))
        fired = [i for i, te in enumerate(sol.t_events) if len(te)]
        assert len(fired) == 1
        t, s = sol.t_events[fired[0]][0], sol.y_events[fired[0]][0]
        times.append(t)
        states.append(s)
        if events[0] is touchdown:
            legs = [foot, s[0] + L0 * np.cos(alpha)]
        else:
            legs = [f for i, f in enumerate(legs) if i != fired[0]]
        events = [takeoff(f) for f in legs]

    def at(when):
        if when > t:  # ballistic flight after the last takeoff
            dt = when - t
            return np.array([s[0] + s[2] * dt, s[1] + s[3] * dt - 0.5 * G * dt * dt, s[2],
                             s[3] - G * dt]), []
        start, dense, feet = [seg for seg in segments if seg[0] <= when][-1]
        return dense(when), feet
    return np.array(times), np.array(states), at


def test_dynamics_kernel_matches_eq_3_1_on_random_states():
    rng = np.random.default_rng(3)
    for b in (0.0, 300.0):
        p = smm.params(mass=M, leg_length=L0, gravity=G, damping=b)
        for n in (0, 1, 2):
            for _ in range(50):
                s = np.array([rng.uniform(-0.3, 0.3), rng.uniform(0.7, 1.0),
                              rng.uniform(-1, 4), rng.uniform(-2, 2)])
                feet, k = rng.uniform(-0.6, 0.6, 2), rng.uniform(8e3, 7e4, 2)
                c = np.array([n, feet[0], feet[1], k[0], k[1]], dtype=float)
                ds = np.empty(4)
                smm.dynamics(s, c, p, ds)
                np.testing.assert_array_equal(ds[:2], s[2:])
                ref = _reference_accel(s, feet[:n], k[:n], b) if n else np.array([0.0, -G])
                np.testing.assert_allclose(ds[2:], ref, rtol=1e-12, atol=1e-12)


def test_walking_step_events_match_a_tight_scipy_integration():
    s0, feet = _walking_start()
    alpha = np.radians(70.0)
    t_ref, s_ref, _ = _reference_walk(s0, feet[0], alpha)
    u = np.array([K, K, alpha, 0.0])
    out, out_feet, log = np.empty(4), np.empty(2), np.empty((smm.MAX_EVENTS, 2))
    phase = smm.simulate(smm.SINGLE, s0, feet, u, P, 1.0, 10_000, out, out_feet, log)
    assert phase == smm.FLIGHT
    np.testing.assert_array_equal(log[:3, 1], [smm.TOUCHDOWN, 0, 0])  # then the leading leg
    assert np.max(np.abs(log[:3, 0] - t_ref)) <= 1e-6
    assert 0.05 < t_ref[0] < t_ref[1] < t_ref[2] < 1.0  # a real double support
    events = log[:3, 0].copy()
    for when, s_event in zip(events, s_ref):  # the mass's state is continuous at the events
        smm.simulate(smm.SINGLE, s0, feet, u, P, when, int(when * 1e4) + 1, out, out_feet, log)
        np.testing.assert_allclose(out, s_event, rtol=0, atol=1e-6)


@pytest.mark.parametrize("horizon", [0.2, 0.5, 1.0])  # in double support, single, flight
def test_states_after_the_events_match_a_tight_scipy_integration(horizon):
    s0, feet = _walking_start()
    alpha = np.radians(70.0)
    _, _, at = _reference_walk(s0, feet[0], alpha)
    s_ref, feet_ref = at(horizon)
    u = np.array([K, K, alpha, 0.0])
    out, out_feet, log = np.empty(4), np.empty(2), np.empty((smm.MAX_EVENTS, 2))
    phase = smm.simulate(smm.SINGLE, s0, feet, u, P, horizon, int(horizon * 1e4), out, out_feet,
                         log)
    assert phase == len(feet_ref)
    np.testing.assert_allclose(out_feet[:phase], feet_ref, rtol=0, atol=1e-7)
    np.testing.assert_allclose(out, s_ref, rtol=0, atol=1e-6)


@pytest.mark.parametrize("dt,substeps", [(0.010, 10), (0.010, 3)])
def test_the_default_horizon_chained_finds_the_same_events_and_states(dt, substeps):
    s0, feet = _walking_start()
    alpha = np.radians(70.0)
    t_ref, s_ref, _ = _reference_walk(s0, feet[0], alpha)
    phase, s, log = smm.SINGLE, s0.copy(), np.empty((smm.MAX_EVENTS, 2))
    out, out_feet, times, states = np.empty(4), np.empty(2), [], []
    for i in range(int(round(t_ref[-1] / dt)) + 2):
        u = np.array([K, K, alpha, 0.0 if not times else 1.0])  # one step: no second placement
        new = smm.simulate(phase, s, feet, u, P, dt, substeps, out, out_feet, log)
        for t, code in log[~np.isnan(log[:, 0])]:
            times.append(i * dt + t)
        if new != phase:
            states.append(out.copy())
        phase, s, feet = new, out.copy(), out_feet.copy()
    assert len(times) == 3
    assert np.max(np.abs(np.array(times) - t_ref)) <= 1e-6


def _energy(s, feet, n, k=K):
    springs = sum(0.5 * k * (L0 - np.hypot(s[0] - f, s[1])) ** 2 for f in feet[:n])
    return 0.5 * M * (s[2] ** 2 + s[3] ** 2) + M * G * s[1] + springs


def test_the_passive_model_conserves_energy_through_single_double_single():
    s0, feet = _walking_start()
    u = np.array([K, K, np.radians(70.0), 0.0])
    e0 = _energy(s0, feet, 1)
    out, out_feet, log = np.empty(4), np.empty(2), np.empty((smm.MAX_EVENTS, 2))
    phase, s, seen = smm.SINGLE, s0, []
    for _ in range(40):  # 0.4 s: touchdown, the trailing leg's takeoff, then single support
        phase = smm.simulate(phase, s, feet, u, P, 0.010, 100, out, out_feet, log)
        if phase == smm.DOUBLE:
            u[smm.PLACE_TIME] = 1.0  # the leg that lifts off next swings without landing
        s, feet = out.copy(), out_feet.copy()
        seen.append(phase)
        assert _energy(s, feet, phase) == pytest.approx(e0, rel=1e-9)
    assert smm.DOUBLE in seen and seen[-1] == smm.SINGLE


def test_damping_changes_the_energy_with_the_sign_of_b():
    s0, feet = _walking_start()
    u = np.array([K, K, np.radians(70.0), 1.0])  # the swing leg stays up
    out, out_feet, log = np.empty(4), np.empty(2), np.empty((smm.MAX_EVENTS, 2))
    e0 = _energy(s0, feet, 1)
    for b, sign in ((-2000.0, -1), (2000.0, 1)):
        p = smm.params(mass=M, leg_length=L0, gravity=G, damping=b)
        assert smm.simulate(smm.SINGLE, s0, feet, u, p, 0.05, 50, out, out_feet, log) == smm.SINGLE
        assert np.sign(_energy(out, out_feet, 1) - e0) == sign


def test_a_leg_placed_below_its_touchdown_height_lands_at_once_along_its_angle():
    s = np.array([0.0, 0.9, 1.0, -0.3])
    alpha = np.radians(80.0)
    u = np.array([K, K, alpha, 0.004])
    out, out_feet, log = np.empty(4), np.empty(2), np.empty((smm.MAX_EVENTS, 2))
    assert smm.simulate(smm.FLIGHT, s, np.full(2, np.nan), u, P, 0.010, 10, out, out_feet,
                        log) == smm.SINGLE
    assert log[0, 1] == smm.TOUCHDOWN and log[0, 0] == pytest.approx(0.004, abs=1e-15)
    # the foot lies on the ray at α through the mass at the moment of placement
    x_at, z_at = 1.0 * 0.004, 0.9 - 0.3 * 0.004 - 0.5 * G * 0.004 ** 2
    assert out_feet[0] == pytest.approx(x_at + z_at / np.tan(alpha), abs=1e-12)


def test_a_mass_that_reaches_the_ground_has_fallen():
    out, out_feet, log = np.empty(4), np.empty(2), np.empty((smm.MAX_EVENTS, 2))
    s = np.array([0.0, 0.01, 0.0, -1.0])
    u = np.array([K, K, 1.0, 1.0])
    assert smm.simulate(smm.FLIGHT, s, np.full(2, np.nan), u, P, 0.1, 10, out, out_feet,
                        log) == smm.FALLEN
    assert np.all(np.isnan(out))


def _random_encoding(rng, phase):
    vel = [rng.uniform(-1, 4), rng.uniform(-2, 2)]
    if phase == smm.FLIGHT:
        return np.array([rng.uniform(0.5, 1.5), *vel])
    if phase == smm.SINGLE:
        return np.array([rng.uniform(np.radians(40), np.radians(140)), rng.uniform(0.8, L0), *vel])
    while True:
        lead, trail, d = rng.uniform(0.8, L0), rng.uniform(0.8, L0), rng.uniform(0.25, 1.3)
        if lead + trail > d and abs(lead - trail) < d:
            return np.array([lead, trail, d, *vel])


@pytest.mark.parametrize("phase", [smm.FLIGHT, smm.SINGLE, smm.DOUBLE])
def test_encodings_round_trip_on_random_feasible_states(phase):
    rng = np.random.default_rng(phase)
    s, feet, back = np.empty(4), np.empty(2), np.empty(smm.ENCODING_DIM[phase])
    for _ in range(200):
        e = _random_encoding(rng, phase)
        assert smm.feasible(phase, e, P)
        assert smm.decode(phase, e, P, s, feet)
        assert s[1] > 0
        for f in feet[:phase]:
            assert np.hypot(s[0] - f, s[1]) <= L0 + 1e-12
        shift = rng.uniform(-5, 5)  # the encoding does not see where along the ground it is
        smm.encode(phase, s + np.array([shift, 0, 0, 0]), feet + shift, back)
        np.testing.assert_allclose(back, e, rtol=0, atol=1e-12)
    if phase == smm.DOUBLE:  # the legs' order does not matter: the leading foot is ahead
        smm.encode(phase, s, feet[::-1].copy(), back)
        np.testing.assert_allclose(back, e, atol=1e-12)


@pytest.mark.parametrize("phase,e", [
    (smm.FLIGHT, [-0.1, 1.0, 0.0]),
    (smm.SINGLE, [np.radians(90), 1.01, 1.0, 0.0]),  # longer than the rest length
    (smm.SINGLE, [np.radians(190), 0.9, 1.0, 0.0]),  # below the ground
    (smm.DOUBLE, [0.9, 0.9, 1.9, 1.0, 0.0]),  # two legs shorter than the step
    (smm.DOUBLE, [0.95, 0.3, 0.6, 1.0, 0.0]),  # a leg longer than the other and the step
    (smm.DOUBLE, [0.9, 0.8, 0.1, 1.0, 0.0]),
    (smm.DOUBLE, [1.05, 0.9, 0.8, 1.0, 0.0]),  # longer than the rest length
    (smm.DOUBLE, [0.9, 0.9, -0.5, 1.0, 0.0]),  # the leading foot behind
])
def test_infeasible_encodings_are_rejected(phase, e):
    s, feet = np.empty(4), np.empty(2)
    assert not smm.feasible(phase, np.array(e), P)
    assert not smm.decode(phase, np.array(e), P, s, feet)
    assert np.all(np.isnan(s))
