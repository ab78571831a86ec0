"""The experiment recipes, on small settings."""

import pytest

from core.experiments import EXPERIMENTS, get_experiment


def test_stilman_pendulum_trajectories_settle_on_the_constant_energy_cycle():
    exp = get_experiment("stilman2005_pendulum")
    params = exp.validate({"theta_divisions": 61, "velocity_divisions": 61, "torque_divisions": 11,
                           "rollouts_theta": 4, "rollouts_velocity": 4, "duration_s": 8.0})
    result = exp.run(params)
    s = result.summary
    assert s["solve_converged"] and s["trajectories"] == 16
    assert s["converged_fraction"] >= 0.9
    assert s["energy_error_final"] < 0.05
    assert 50 < s["limit_cycle_amplitude_deg"] < 70  # E_des is the energy of a 60° swing
    assert s["valley_energy_error"] < 0.1  # Fig. 2: the valley of V is the constant-energy cycle
    assert result.artifacts["rollout_energy"][0].shape == (16, 401)


def test_experiment_params_are_validated():
    exp = get_experiment("stilman2005_pendulum")
    with pytest.raises(ValueError, match="no parameter"):
        exp.validate({"speed": 1})
    with pytest.raises(ValueError, match="gamma"):
        exp.validate({"gamma": 1.5})
    with pytest.raises(ValueError, match="integer"):
        exp.validate({"theta_divisions": 10.5})
    with pytest.raises(ValueError, match="unknown experiment"):
        get_experiment("nope")
    # found by probing (2026-12-20): 1e308 "succeeded" as a time step, and 10**30 reached
    # NumPy as an object ("ufunc 'isfinite' not supported")
    with pytest.raises(ValueError, match=r"'torque_limit' must lie within ±1e\+09"):
        exp.validate({"torque_limit": 1e308})
    biped = get_experiment("martin2019_biped_policy")
    for dt in (10**30, 5.0):
        with pytest.raises(ValueError, match="dt"):
            biped.validate({"dt": dt})
    with pytest.raises(ValueError, match=r"'seed' must lie within"):
        get_experiment("martin2019_fit").validate({"job": "x", "seed": 10**30})
    assert isinstance(exp.validate({"torque_limit": 2})["torque_limit"], float)
    assert all(e.describe()["params"] for e in EXPERIMENTS.values())


def test_a_swing_leg_design_without_a_policy_runs_no_trials_and_says_so():
    """Found by probing (2026-12-25): its NaN gains ran as trials that all 'diverged'."""
    exp = get_experiment("morimoto2003_swing_leg")
    s = exp.run(exp.validate({"trials": 2, "max_iterations": 30, "G": 0.01, "raise_G": 0})).summary
    assert s["no_policy"] == ["minimax"] and "no local policy" in s["designs"]["minimax"]["stop"]
    assert s["table7"]["minimax"] is None and s["table8"]["minimax"] is None
    assert s["diverged"] == {"pd": 0, "ddp": 0}
    assert s["table7"]["ddp"] > 0 and s["table7_sd"]["ddp"] is not None


def test_the_swing_leg_spread_is_a_sample_sd_and_one_trial_has_none():
    exp = get_experiment("morimoto2003_swing_leg")
    one = exp.run(exp.validate({"trials": 1})).summary
    assert one["table7_sd"] == {"pd": None, "ddp": None, "minimax": None}   # not a spread of 0
    two = exp.run(exp.validate({"trials": 2})).summary
    for method, sd in two["table7_sd"].items():
        # two trials a and b, mean m: the sample s.d. is |a - b| / √2 = √2 |a - m|
        first_of_two = 2 * two["table7"][method] - one["table7"][method]   # the same first leg
        assert sd == pytest.approx(abs(one["table7"][method] - first_of_two) / 2 ** 0.5, rel=1e-9)
