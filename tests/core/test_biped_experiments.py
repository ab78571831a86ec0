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
    # found by probing (2026-12-25): the solve ran, then the rollout's arrays did not fit
    ({"cost": "time", "dt": 1e-300}, "control horizons: at most 1e\\+07"),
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


@pytest.mark.parametrize("quantity", ["stiffness", "value"])
def test_fits_of_a_solved_policy_give_r2_tables_with_one_best_subset_per_size(basins, quantity):
    experiment = get_experiment("martin2019_fit")
    v = experiment.validate({"job": "local", "gait": "running", "max_terms": 3, "samples": 5000,
                             "quantity": quantity})
    out = experiment.run(v, inputs=_fit_inputs(experiment, v, basins, COARSE)).summary
    for phase in ("single", "double"):
        table = out[phase]["table"]
        assert [row["size"] for row in table] == [1, 2, 3]
        r2 = [row["r2"] for row in table]
        assert all(0 <= a <= b <= 1 for a, b in zip(r2, r2[1:]))  # nested best subsets
        assert 0 < out[phase]["kept"] <= out[phase]["samples"] <= 5000
        assert set(table[-1]["weights"]) == {"1", *table[-1]["terms"]}


def _fit_inputs(experiment, v, basins, source_params):
    _, names = experiment.inputs(v)
    return {**{n: (basins.artifacts[n][0], basins.artifacts[n][1]) for n in names},
            "__spec__": {"kind": "experiment", "name": "martin2019_basins", "params": source_params}}


def test_a_fit_takes_the_basin_and_the_leg_length_from_the_solve_it_reads(basins):
    """Found by probing (2026-12-25): the fit had its own leg_length and fail_value, 1.0 unless
    given, so a solve with other values was fitted with the wrong basis and basin."""
    experiment = get_experiment("martin2019_fit")
    v = experiment.validate({"job": "local", "gait": "running", "max_terms": 1, "samples": 5000,
                             "quantity": "value"})
    own = experiment.run(v, inputs=_fit_inputs(experiment, v, basins, COARSE)).summary
    assert (own["leg_length"], own["fail_value"]) == (1.0, 1.0)
    # a fail value above every node: the nodes of the fail value count as basin too
    wide = experiment.run(v, inputs=_fit_inputs(experiment, v, basins,
                                                {**COARSE, "fail_value": 2.0})).summary
    assert wide["fail_value"] == 2.0
    assert own["flight"]["samples"] < wide["flight"]["samples"] <= 7 * 21 * 21   # all sampled
    short = experiment.run(v, inputs=_fit_inputs(experiment, v, basins,
                                                 {**COARSE, "leg_length": 0.9})).summary
    assert short["leg_length"] == 0.9
    with pytest.raises(ValueError, match=r"no parameter\(s\) \['leg_length'\]"):
        experiment.validate({"job": "x", "leg_length": 0.9})


def test_a_value_fit_recovers_a_table_built_from_its_own_basis():
    """Give the recipe a value table that is exactly 0.3 + 0.2 z − 0.05 ẋ² in flight."""
    from core.experiments import martin2019_fit
    axes = [{"name": n, "lower": lo, "upper": hi, "divisions": k}
            for n, lo, hi, k in (("z", 0.6, 1.2, 13), ("x_dot", -1, 4, 26), ("z_dot", -2, 2, 21))]
    s = martin2019_fit.state_variables("flight", axes, 1.0)
    value = 0.3 + 0.2 * s["z"] - 0.05 * s["xd"] ** 2
    flight = martin2019_fit.fit_value_function(s, value, list(martin2019_fit.COM_BASIS), 2)
    best = flight.table[1]
    assert set(best.terms) == {"z", "xd^2"} and best.r2 == pytest.approx(1.0)
    assert best.weights["z"] == pytest.approx(0.2) and best.weights["xd^2"] == pytest.approx(-0.05)


@pytest.mark.parametrize("params, message", [
    ({"max_terms": 8}, "least-squares fits"), ({"samples": 60000}, "at most 50,000"),
    ({"job": ""}, "non-empty string"), ({"gait": "hopping"}, "must be one of"),
    # found by probing (2026-12-25): this failed at run time, "only 0 finite points to fit"
    ({"samples": 2, "max_terms": 5}, "at least max_terms \\+ 2 = 7")])
def test_bad_fit_specs_are_refused(params, message):
    with pytest.raises(ValueError, match=message):
        get_experiment("martin2019_fit").validate({"job": "x", **params})


def test_a_motion_library_rolls_out_every_start_and_finds_the_nearest(basins):
    from core.biped.library import LibraryIndex
    experiment = get_experiment("martin2019_motion_library")
    v = experiment.validate({"job": "local", "gait": "running", "apex_z_divisions": 3,
                             "stance_z_divisions": 3, "x_dot_divisions": 4, "chunk_size": 7,
                             "duration": 0.3})
    inputs = {n: basins.artifacts[n][:2] for n in experiment.inputs(v)[1]}
    inputs["__spec__"] = {"params": get_experiment("martin2019_basins").validate(COARSE)}
    assert experiment.chunks(v) == 4  # 24 starts in chunks of 7
    whole = experiment.run(v, inputs=inputs)
    prepared = experiment.prepared(v, inputs)
    parts = [experiment.run_chunk(v, prepared, i) for i in range(experiment.chunks(v))]
    again = experiment.merge(v, parts)
    rows, offsets = whole.artifacts["library_rows"][0], whole.artifacts["library_offsets"][0]
    assert np.array_equal(rows, again.artifacts["library_rows"][0])
    assert len(offsets) == 25 and offsets[-1] == len(rows) and (np.diff(offsets) > 0).all()
    starts = whole.artifacts["library_starts"][0]
    first_rows = rows[offsets[:-1]]
    assert np.allclose(first_rows[:, 2:5], starts[:, 1:], atol=1e-6)  # each starts at its start
    index = LibraryIndex(starts)
    for k in (0, 13, 23):
        probe = starts[k, 1:] + np.array([0.001, 0.01, 0.005])
        assert index.nearest(probe, int(starts[k, 0])).index == k
    # found by probing (2026-12-20): a start this far off overflowed the squared distance,
    # and scipy's "no neighbour" index n raised an IndexError (a 500 from the API)
    with pytest.raises(ValueError, match="too far from every start"):
        index.nearest(np.array([1e200, 0.0, 0.0]))


def test_spring_damper_legs_reach_the_model():
    from core.experiments import biped_common
    from core.models import smm
    v = get_experiment("martin2019_biped_policy").validate({**COARSE, "damping": -400.0})
    problem = biped_common.problem(v, biped_common.targets_of(v)[0])
    assert problem.params[smm.DAMPING] == -400.0
