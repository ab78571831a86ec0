"""The spring-mass stride on the apex section against a tight float64 integration."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from core.experiments import get_experiment
from core.experiments.martin2019_fig3_4 import deadbeat_angle
from core.models import slip_apex

MODEL = slip_apex.build(speed=5.0, apex_height=1.0, mass=80.0, leg_length=1.0, stiffness=20000.0)
P = MODEL.params
M, L0, K, G = 80.0, 1.0, 20000.0, 9.81


def _touchdown(y, alpha):
    vx = np.sqrt(2 * (P[slip_apex.ENERGY] - M * G * y) / M)
    z = L0 * np.sin(alpha)
    return np.array([-L0 * np.cos(alpha), z, vx, -np.sqrt(2 * G * (y - z))])


def _reference_stance(s0):
    def rhs(_, s):
        length = np.hypot(s[0], s[1])
        f = K * (L0 - length) / (M * length)
        return [s[2], s[3], f * s[0], f * s[1] - G]

    def takeoff(_, s):
        return np.hypot(s[0], s[1]) - L0
    takeoff.terminal, takeoff.direction = True, 1
    sol = solve_ivp(rhs, (1e-9, 2.0), s0, events=takeoff, rtol=1e-12, atol=1e-13, method="DOP853")
    return sol.t_events[0][0], sol.y_events[0][0]


@pytest.mark.parametrize("y,alpha_deg", [(1.0, 66.0), (0.95, 63.0), (1.2, 70.0), (1.1, 75.0)])
def test_stance_takeoff_matches_a_tight_float64_integration(y, alpha_deg):
    s0 = _touchdown(y, np.radians(alpha_deg))
    out = np.empty(4)
    t = slip_apex.stance(s0[0], s0[1], s0[2], s0[3], P, out)
    t_ref, s_ref = _reference_stance(s0)
    assert abs(t - t_ref) < 1e-6  # the event is located to 1e-6 s
    np.testing.assert_allclose(out, s_ref, atol=1e-6)
    assert np.hypot(out[0], out[1]) == pytest.approx(L0, abs=1e-8)


def test_the_passive_stance_conserves_energy():
    s0 = _touchdown(1.05, np.radians(68.0))
    out = np.empty(4)
    slip_apex.stance(s0[0], s0[1], s0[2], s0[3], P, out)

    def energy(s):  # the spring is at rest length at touchdown and takeoff
        return 0.5 * M * (s[2] ** 2 + s[3] ** 2) + M * G * s[1]
    assert energy(out) == pytest.approx(energy(s0), rel=1e-10)
    assert energy(s0) == pytest.approx(P[slip_apex.ENERGY], rel=1e-12)


def test_apex_return_map_and_its_deadbeat_inverse():
    alpha = deadbeat_angle(1.0, P, np.radians(40), np.radians(89))
    assert 60 < np.degrees(alpha) < 72
    assert slip_apex.apex_return(1.0, alpha, P) == pytest.approx(1.0, abs=1e-9)  # a periodic gait
    for y in (0.92, 1.1, 1.25):
        a = deadbeat_angle(y, P, np.radians(40), np.radians(89))
        assert slip_apex.apex_return(y, a, P) == pytest.approx(1.0, abs=1e-9)
    # steeper landings rebound lower on this branch
    assert slip_apex.apex_return(1.0, alpha + 0.02, P) < 1.0 < slip_apex.apex_return(1.0, alpha - 0.02, P)


@pytest.mark.parametrize("y,alpha_deg", [(0.5, 80.0), (1.0, 89.9), (1.0, -10.0), (9.0, 60.0)])
def test_impossible_strides_arrive_nowhere(y, alpha_deg):
    assert np.isnan(slip_apex.apex_return(y, np.radians(alpha_deg), P))


def test_fig3_4_dp_policy_matches_root_finding_better_than_the_thesis():
    exp = get_experiment("martin2019_fig3_4")
    s = exp.run(exp.validate({"apex_divisions": 21, "angle_divisions": 197})).summary
    assert s["solve_converged"] and s["states_compared"] == 21
    # thesis: 0.59° ± 0.38°; half the 0.25° angle step bounds a perfect DP's error
    assert s["mean_abs_deg"] < 0.59 and s["sd_abs_deg"] < 0.38
    assert s["max_abs_deg"] <= 0.5 * s["angle_step_deg"] + 0.05
    with pytest.raises(ValueError, match="between"):
        exp.validate({"apex_height": 2.0})
    with pytest.raises(ValueError, match="positive"):
        exp.validate({"stiffness": -1.0})


def test_a_stride_map_that_is_not_finite_fails_with_the_recipes_own_reason():
    """Found by probing (2026-12-25): it failed with the DP's advice to try a smaller dt or an
    outside_value, which this recipe does not have."""
    exp = get_experiment("martin2019_fig3_4")
    v = exp.validate({"apex_divisions": 11, "angle_divisions": 51, "max_iterations": 50,
                      "stiffness": 1e-300})
    with pytest.raises(ValueError, match="stride map is not finite"):
        exp.run(v)
