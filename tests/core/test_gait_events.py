"""The discrete gait-event DP (thesis Sec. 3.5.2): event maps against a tight scipy
integration, energy, event costs, a small solve and its rollouts, and bad problems."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from core.biped import RUNNING, Target
from core.biped.gait_events import GaitEventProblem, solve, table_3_2_grids
from core.biped.gait_events.rollout import EventTables, rollout
from core.experiments import get_experiment
from core.models import smm
from core.models.smm import event_costs
from core.models.smm.event_map import (CONTACT_A, CONTACT_B, DISTANCE, ELAPSED, EVENT_LOG, FA,
                                       FAILED, IMPULSE_A, IMPULSE_B, N_STATS, SSA, SSI, SURFACES,
                                       TRACE_COLUMNS, WORK, next_event)

M, L0, G = 80.0, 1.0, 9.81
P = smm.params(mass=M, leg_length=L0, gravity=G)
KS = M * G / L0  # N/m per m g / l0
OPTS = dict(method="DOP853", rtol=1e-12, atol=1e-13)


def _map(surface, e, u, step=0.005, max_time=2.0, rows=0, min_leg=0.0):
    out = {"work": np.empty((7, 4)), "pp": np.empty(4), "cur": np.empty(4), "c": np.empty(5),
           "stats": np.empty(N_STATS), "trace": np.empty((rows, TRACE_COLUMNS)),
           "log": np.empty((EVENT_LOG, 3))}
    arrival, n = next_event(surface, np.asarray(e, float), np.asarray(u, float), P, step,
                            max_time, min_leg, out["work"], out["pp"], out["cur"], out["c"], out["stats"],
                            out["trace"], out["log"])
    return arrival, n, out


def _force(s, foot, k, b):
    dx = s[0] - foot
    length = np.hypot(dx, s[1])
    rate = (dx * s[2] + s[1] * s[3]) / length
    return k * (L0 - length) + b * (L0 - length) * rate, dx / length, s[1] / length, rate


def _stance_rhs(feet, ks, b):
    """State (x, z, ẋ, ż, impulse per leg, positive work) under the legs on ``feet``."""
    def f(_, y):
        ax, az, dimp, dwork = 0.0, -G, [0.0, 0.0], 0.0
        for i, (foot, k) in enumerate(zip(feet, ks)):
            force, cx, cz, rate = _force(y[:4], foot, k, b)
            ax, az = ax + force * cx / M, az + force * cz / M
            dimp[i] = force
            dwork += max(force * rate, 0.0)
        return [y[2], y[3], ax, az, *dimp, dwork]
    return f


def _event(fn, direction):
    fn.terminal, fn.direction = True, direction
    return fn


def test_flight_apex_lands_where_and_when_the_ballistic_flight_says():
    alpha = np.radians(80.0)
    arrival, _, o = _map(FA, [1.05, 2.0], [np.nan, 30 * KS, 0.0, alpha])
    assert arrival == SSI
    drop = 1.05 - L0 * np.sin(alpha)
    t = np.sqrt(2 * drop / G)
    assert abs(o["stats"][ELAPSED] - t) < 2e-8
    assert np.allclose(o["cur"], [2.0 * t, L0 * np.sin(alpha), 2.0, -G * t], atol=1e-7)
    assert np.isclose(o["c"][1] - o["cur"][0], L0 * np.cos(alpha))  # the foot, l0 cos α ahead
    assert o["stats"][CONTACT_A] == o["stats"][CONTACT_B] == 0.0


def test_a_swing_leg_that_cannot_clear_the_ground_fails_the_control():
    assert _map(FA, [0.95, 1.0], [np.nan, 30 * KS, 0.0, np.radians(80.0)])[0] == FAILED
    assert _map(SSA, [np.radians(90.0), 0.96, 1.0], [30 * KS] * 2 + [0.0, np.radians(80.0)])[0] == FAILED


@pytest.mark.parametrize("b", [0.0, 4.0 * KS, -4.0 * KS])
def test_single_support_start_to_takeoff_and_flight_apex_matches_scipy(b):
    """SSI at touchdown of a run: compression, takeoff, then the apex of the flight."""
    alpha, k = np.radians(78.0), 40 * KS
    e = [alpha, L0, 3.0, -0.8]
    arrival, _, o = _map(SSI, e, [k, np.nan, b, np.nan])
    assert arrival == FA
    foot = L0 * np.cos(alpha)
    y0 = [0.0, L0 * np.sin(alpha), 3.0, -0.8, 0.0, 0.0, 0.0]
    takeoff = _event(lambda _, y: (y[0] - foot) ** 2 + y[1] ** 2 - L0 ** 2, 1)
    stance = solve_ivp(_stance_rhs([foot], [k], b), (0, 2), y0, events=takeoff, **OPTS)
    t_off, y_off = stance.t_events[0][0], stance.y_events[0][0]
    t_apex = t_off + y_off[3] / G
    assert abs(o["stats"][ELAPSED] - t_apex) < 1e-6
    assert abs(o["stats"][CONTACT_A] - t_off) < 1e-6
    assert np.isclose(o["cur"][1], y_off[1] + y_off[3] ** 2 / (2 * G), atol=1e-6)
    assert np.isclose(o["cur"][2], y_off[2], atol=1e-6)
    assert abs(o["cur"][3]) < 1e-6
    assert np.isclose(o["stats"][IMPULSE_A], y_off[4], rtol=2e-3)  # trapezoid over 5 ms steps
    assert np.isclose(o["stats"][WORK], y_off[6], rtol=2e-3)
    assert np.isclose(o["stats"][DISTANCE], o["cur"][0])


def test_a_leg_compressed_past_the_kinematic_limit_fails_the_control():
    e, u = [np.radians(78.0), L0, 3.0, -0.8], [20 * KS, np.nan, 0.0, np.nan]
    free = _map(SSI, e, u, rows=400)
    assert free[0] != FAILED
    trace = free[2]["trace"][:free[1]]
    assert np.nanmin(np.hypot(trace[:, 1] - trace[:, 8], trace[:, 2])) < 0.94  # a soft leg sinks
    assert _map(SSI, e, u, min_leg=0.94)[0] == FAILED
    stiff = [60 * KS, np.nan, -10 * KS, np.nan]  # the stiffest, most dissipating leg holds
    assert _map(SSI, e, stiff, min_leg=0.94)[0] == FA


def _energy(s, feet, ks):
    springs = sum(0.5 * k * (L0 - np.hypot(s[0] - f, s[1])) ** 2 for f, k in zip(feet, ks))
    return 0.5 * M * (s[2] ** 2 + s[3] ** 2) + M * G * s[1] + springs


@pytest.mark.parametrize("b, sign", [(0.0, 0), (5.0 * KS, 1), (-5.0 * KS, -1)])
def test_spring_legs_keep_the_energy_and_damping_adds_or_removes_it(b, sign):
    alpha, length, k = np.radians(80.0), 0.97, 35 * KS
    e = [alpha, length, 1.2, -0.3]  # falling onto the leg, then rising to the apex
    s0 = [0.0, length * np.sin(alpha), 1.2, -0.3]
    arrival, _, o = _map(SSI, e, [k, np.nan, b, np.nan], step=0.001)
    assert arrival in (FA, SSA)
    feet = [] if arrival == FA else [o["c"][1]]
    change = _energy(o["cur"], feet, [k]) - _energy(s0, [length * np.cos(alpha)], [k])
    if sign == 0:
        assert abs(change) < 1e-6 * M * G
    else:
        assert np.sign(change) == sign and abs(change) > 1.0, change  # b (l0 − l) l̇² ≈ 3–4 J


def test_single_support_apex_through_double_support_matches_scipy():
    """SSA → swing leg lands → double support → the trailing leg takes off → SSI."""
    alpha_s, k0, k1, b = np.radians(78.0), 30 * KS, 45 * KS, 2.0 * KS
    e = [np.radians(88.0), 0.995, 1.2]
    arrival, _, o = _map(SSA, e, [k0, k1, b, alpha_s])
    assert arrival == SSI
    foot0 = 0.995 * np.cos(np.radians(88.0))
    y0 = [0.0, 0.995 * np.sin(np.radians(88.0)), 1.2, 0.0, 0.0, 0.0, 0.0]
    land = _event(lambda _, y: L0 * np.sin(alpha_s) - y[1], 1)
    single = solve_ivp(_stance_rhs([foot0], [k0], b), (0, 2), y0, events=land, **OPTS)
    t1, y1 = single.t_events[0][0], single.y_events[0][0]
    foot1 = y1[0] + L0 * np.cos(alpha_s)
    offs = [_event(lambda _, y, f=f: (y[0] - f) ** 2 + y[1] ** 2 - L0 ** 2, 1) for f in (foot0, foot1)]
    double = solve_ivp(_stance_rhs([foot0, foot1], [k0, k1], b), (t1, t1 + 2), y1, events=offs, **OPTS)
    assert len(double.t_events[0]) == 1  # the trailing leg leaves first
    t2, y2 = double.t_events[0][0], double.y_events[0][0]
    assert abs(o["stats"][ELAPSED] - t2) < 1e-6
    assert np.allclose(o["cur"], y2[:4], atol=1e-6)
    assert np.isclose(o["c"][1], foot1, atol=1e-6)  # single support on the new leg
    assert np.isclose(o["stats"][CONTACT_A], t2, atol=1e-6)
    assert np.isclose(o["stats"][CONTACT_B], t2 - t1, atol=1e-6)
    assert np.isclose(o["stats"][IMPULSE_B], y2[5], rtol=2e-3)


def test_event_costs_follow_eq_3_13_to_3_16():
    stats = np.zeros(N_STATS)
    stats[ELAPSED], stats[IMPULSE_A], stats[CONTACT_A] = 0.4, 300.0, 0.2
    stats[IMPULSE_B], stats[CONTACT_B], stats[WORK], stats[DISTANCE] = 100.0, 0.1, 50.0, 0.5
    w = event_costs.weights("time", mu_t=2.0)
    assert np.allclose(event_costs.event_cost(stats, 1.0, P, w), (1 - np.exp(-0.8), np.exp(-0.8)))
    w = event_costs.weights("impulse", mu_impulse=1e-4, mu_xdot=0.5, xdot_desired=3.0)
    assert np.isclose(event_costs.event_cost(stats, 2.0, P, w)[0], 1e-4 * 400 ** 2 + 0.5)
    w = event_costs.weights("legforce", mu_impulse=1e-4, mu_xdot=0.5, xdot_desired=3.0)
    assert np.isclose(event_costs.event_cost(stats, 2.0, P, w)[0], 1e-4 * (1500 + 1000) ** 2 + 0.5)
    w = event_costs.weights("work", mu_contact=4.0)
    assert np.isclose(event_costs.event_cost(stats, 2.0, P, w)[0], 50 / (M * G * 0.5) / (4 * 0.3))
    flight = np.zeros(N_STATS)
    flight[ELAPSED] = 0.1
    assert event_costs.event_cost(flight, 2.0, P, w)[0] == 0.0
    with pytest.raises(ValueError, match="unknown event cost"):
        event_costs.weights("speed")


# Table 3.2's speed steps (0.1 m/s) with 4° and 2 cm steps on the leg: 19,950 nodes
SMALL = dict(apex_z=(0.97, 1.15, 10), alpha_deg=(76.0, 100.0, 7), leg=(0.94, 1.0, 4),
             x_dot=(-0.2, 3.2, 35), z_dot=(-1.2, 0.6, 19))


def _solve(min_leg_length):
    problem = GaitEventProblem(P, table_3_2_grids(**SMALL), RUNNING, max_rounds=25,
                               min_leg_length=min_leg_length)
    return problem, solve(problem)


@pytest.fixture(scope="module")
def running():
    """Table 3.2's bounds checked at the gait events only."""
    return _solve(0.0)


@pytest.fixture(scope="module")
def safe():
    """Table 3.2's leg-length bound also held between events (the default)."""
    return _solve(None)


def test_a_small_running_solve_fills_a_basin_on_every_surface(running):
    problem, result = running
    sizes = result.basin_sizes()
    assert sizes["single_start"] > 0.5 * problem.sizes[1]
    assert sizes["flight_apex"] > 0.3 * problem.sizes[0] and sizes["single_apex"] > 0
    value = np.concatenate([v.ravel() for v in result.value])
    assert value.min() == 0.0 and value.max() <= problem.fail_value
    t = result.time[SSI]
    assert np.all(t[problem.target_mask()[problem.offsets[1]:problem.offsets[2]].reshape(t.shape) == 1] == 0)
    policy = result.policy[FA][result.basin[FA] == 1]  # FA controls only the landing angle
    assert np.all(np.isnan(policy[:, :3]))
    lo, hi = problem.landing_angle
    assert np.all((policy[:, 3] >= lo) & (policy[:, 3] <= hi))


def test_the_policy_artifacts_offer_only_the_controls_each_surface_has(running):
    """Found by probing (2026-12-25): the dashboard offered k_stance, k_swing and damping on
    the flight apex, where every value is NaN, and the units sat in the labels."""
    from core.biped.gait_events.problem import POLICY_COLUMNS, UNUSED_CONTROLS
    from core.experiments.martin2019_gait_events import _tables

    problem, result = running
    tables = _tables("running", problem, result)
    for q, surface in enumerate(SURFACES):
        policy = result.policy[q][result.basin[q] == 1]
        never = [j for j in range(len(POLICY_COLUMNS)) if np.all(np.isnan(policy[:, j]))]
        controls = tables[f"running_policy_{surface}"][1][-1]
        assert controls["unused"] == never == list(UNUSED_CONTROLS[q]), surface
        assert controls["labels"] == list(POLICY_COLUMNS) and controls["units"][0] == "m g / l0"


def _stance_lengths(r):
    legs = np.hypot(r.state[:, :1] - r.feet, r.state[:, 1:2])
    return legs[np.isfinite(r.feet)]


@pytest.mark.parametrize("start", [[1.05, 1.0], [1.0, 2.0], [1.0, 3.0]])
def test_rollouts_of_the_running_policy_reach_running_and_keep_it(running, start):
    problem, result = running
    r = rollout(EventTables.from_result(problem, result), FA, start, duration=3.0)
    assert r.end == "duration" and not r.fell
    assert np.isfinite(r.reached_at) and r.reached_at < 2.0
    late = r.time > r.reached_at + 0.5
    assert abs(np.mean(r.state[late, 2]) - 3.0) < 0.3  # still running near 3 m/s afterwards
    surfaces = r.gait_events[:, 1].astype(int)
    assert np.all(surfaces[1:] != surfaces[:-1])  # FA and SSA lead to SSI, SSI away from it
    assert np.all((surfaces[1:] == SSI) | (surfaces[:-1] == SSI))
    assert np.all(np.diff(r.time) > 0)


def test_the_leg_length_limit_shrinks_the_basin_and_holds_in_rollouts(running, safe):
    (problem, free), (_, held) = running, safe
    assert sum(held.basin_sizes().values()) < sum(free.basin_sizes().values())
    assert np.min(_stance_lengths(rollout(EventTables.from_result(problem, free), FA,
                                          [1.0, 2.0]))) < 0.94
    r = rollout(EventTables.from_result(*safe), FA, [1.0, 3.0], duration=3.0)
    assert np.isfinite(r.reached_at) and not r.fell
    assert np.all(_stance_lengths(r) >= 0.94)


def test_bad_gait_event_problems_are_refused_with_the_reason():
    def make(**kw):
        grids = table_3_2_grids(**{**SMALL, **kw.pop("grid", {})})
        return GaitEventProblem(P, grids, kw.pop("target", RUNNING), **kw)

    cases = [(dict(grid={"leg": (0.94, 1.05, 4)}), "rest length"),
             (dict(target=Target(0.95, 3.5, -1.0)), "outside the grid"),
             (dict(target=Target(1.3, 3.0, -1.0)), "no node"),
             (dict(stiffness=(0.0, 60.0)), "positive"),
             (dict(damping=(5.0, -5.0)), "lower <= upper"),
             (dict(landing_angle=(0.5, 3.5)), "landing angles"),
             # found by probing (2026-12-20): a round of 2e9 steps a draw never saw a cancel
             (dict(step=1e-9), "between two checks for a cancel"),
             (dict(max_interval=1e308), "between two checks for a cancel")]
    for kw, reason in cases:
        with pytest.raises(ValueError, match=reason):
            make(**kw)


def test_the_recipe_checks_its_rollout_start_and_names_its_artifacts():
    recipe = get_experiment("martin2019_gait_events")
    small = {"apex_z_divisions": 4, "alpha_deg_divisions": 5, "leg_divisions": 3,
             "x_dot_low": 2.0, "x_dot_divisions": 7, "z_dot_divisions": 10, "max_rounds": 2,
             "target": "running", "start_x_dot": 2.5, "rollout_duration": 0.5}
    with pytest.raises(ValueError, match="outside the flight_apex grid"):
        recipe.validate({**small, "start_z": 0.5})
    with pytest.raises(ValueError, match="must be one of|walking"):
        recipe.validate({**small, "target": "hopping"})
    result = recipe.run(recipe.validate(small))
    assert set(result.summary) >= {"states", "states_per_surface", "running"}
    assert {"running_value_single_start", "running_policy_single_apex", "running_time_flight_apex",
            "running_rollout", "running_rollout_gait_events"} <= set(result.artifacts)
    assert result.summary["running"]["rounds"] == 2


def test_a_recipe_for_both_targets_checks_both_at_submit():
    """Found by probing (2026-12-25): with "both", only the walking target was checked, so a
    grid that leaves out the running target's ż = −1 was accepted and failed at run time."""
    experiment = get_experiment("martin2019_gait_events")
    with pytest.raises(ValueError, match="outside the grid"):
        experiment.validate({"target": "running", "z_dot_low": 0.0})
    with pytest.raises(ValueError, match="outside the grid"):
        experiment.validate({"target": "both", "z_dot_low": 0.0})
