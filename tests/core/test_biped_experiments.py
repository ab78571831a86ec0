"""The biped DP recipes on a coarse grid: their summaries, artifacts and refusals."""

import numpy as np
import pytest

from core.experiments import get_experiment

COARSE = {"flight_z_divisions": 7, "alpha_deg_divisions": 11, "leg_divisions": 5,
          "step_divisions": 8, "x_dot_low": 0.0, "x_dot_divisions": 21, "z_dot_divisions": 21,
          "max_rounds": 40, "tolerance": 1e-4}


@pytest.fixture(scope="module")
def basins():
    experiment = get_experiment("martin2019_basins")
    return experiment.run(experiment.validate(COARSE))


def test_basins_summary_counts_both_basins_and_their_overlap(basins):
    s = basins.summary
    walking, running, overlap = (s["walking_basin_states"], s["running_basin_states"],
                                 s["overlap_states"])
    assert 0 < overlap <= min(walking, running) <= max(walking, running) <= s["states"]
    assert s["overlap_fraction"] == pytest.approx(overlap / (walking + running - overlap))
    for gait in ("walking", "running"):
        per_phase = s[gait]["basin_per_phase"]
        assert sum(per_phase.values()) == s[f"{gait}_basin_states"]
        assert all(per_phase[p] <= s["states_per_phase"][p] for p in per_phase)
    assert s["slice_alpha_deg"] == pytest.approx(90.0)


def test_basins_artifacts_hold_the_alpha_90_slices_and_both_transitions(basins):
    a, s = basins.artifacts, basins.summary
    time_slice, axes, attrs = a["running_time_alpha90"]
    assert time_slice.shape == (5, 21, 21) and [ax["name"] for ax in axes] == ["leg", "x_dot", "z_dot"]
    assert np.isfinite(time_slice).any() and attrs["alpha_deg"] == pytest.approx(90.0)
    assert a["walking_value_double"][0].shape == (5, 5, 8, 21, 21)
    for name in ("walk_to_run", "run_to_walk"):
        table, axes, _ = a[name]
        assert table.shape[1] == len(axes[1]["labels"])
        assert not s[name]["fell"]
    assert s["walk_to_run"]["reached_target"]


def test_a_force_cost_policy_runs_and_reports_its_rollout():
    experiment = get_experiment("martin2019_biped_policy")
    v = experiment.validate({**COARSE, "cost": "force", "fail_value": 10.0, "max_rounds": 10})
    out = experiment.run(v)
    assert out.summary["basin_states"] > 0
    assert "rollout" in out.artifacts and "policy_stiffness_double" in out.artifacts
    assert out.summary["median_time_s"] is None  # no time-to-target for a force cost


@pytest.mark.parametrize("params, message", [
    ({"step_low": 0.1}, "triangle inequality"),
    ({"leg_high": 1.1}, "rest length"),
    ({"x_dot_high": 2.0}, "outside the grid"),
    ({"target_tol_x_dot": 0.0, "target_tol_z": 0.0, "target_tol_z_dot": 0.0,
      "x_dot_divisions": 6}, "no grid node"),
    ({"cost": "speed"}, "must be one of"),
    ({"leg_divisions": 2.5}, "integer"),
])
def test_bad_biped_specs_are_refused(params, message):
    name = "martin2019_biped_policy" if "cost" in params else "martin2019_basins"
    with pytest.raises(ValueError, match=message):
        get_experiment(name).validate({**COARSE, **params})


def test_memory_estimate_grows_with_the_grid():
    experiment = get_experiment("martin2019_basins")
    small = experiment.memory(experiment.validate(COARSE))
    full = experiment.memory(experiment.validate({}))
    assert 400 * 2**20 < full < 1 << 30 and full > 50 * small
