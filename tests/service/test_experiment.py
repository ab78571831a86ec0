"""An experiment job runs a named recipe in the worker and stores its JSON summary."""

import io

import numpy as np

from tests.conftest import wait_status


def test_stilman_pendulum_recipe(sqlite_service):
    with sqlite_service.client() as http:
        listed = {e["name"]: e for e in http.get("/v1/experiments").json()["experiments"]}
        assert listed["stilman2005_pendulum"]["params"]
        response = http.post("/v1/jobs", json={"kind": "experiment", "name": "stilman2005_pendulum",
                                               "params": {}})
        assert response.status_code == 202, response.text
        job = wait_status(http, response.json()["id"], {"succeeded", "failed"}, timeout=300)
        assert job["status"] == "succeeded", job["error"]
        assert job["kind"] == "experiment"
        # The stored spec holds every parameter, defaults filled in.
        assert set(job["spec"]["params"]) == {p["name"] for p in listed["stilman2005_pendulum"]["params"]}
        summary = job["result"]
        assert summary["solve_wall_s"] > 0
        assert 0.0 <= summary["converged_fraction"] <= 1.0
        assert summary["energy_error_final"] >= 0
        assert summary["spec_hash"] == job["spec_hash"]
        assert job["progress"]["iteration"] > 0
        for artifact in job["artifacts"]:
            array = np.load(io.BytesIO(http.get(f"/v1/jobs/{job['id']}/artifacts/{artifact['name']}").content))
            assert list(array.shape) == artifact["shape"]


def test_bad_recipe_params_are_refused(sqlite_service):
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json={"kind": "experiment", "name": "stilman2005_pendulum",
                                               "params": {"gamma": 2.0}})
        assert response.status_code == 422 and "gamma" in response.text
        response = http.post("/v1/jobs", json={"kind": "experiment", "name": "stilman2005_pendulum",
                                               "params": {"no_such_param": 1}})
        assert response.status_code == 422 and "no_such_param" in response.text


def test_recipe_params_of_the_wrong_form_or_size_are_refused(sqlite_service):
    """A number sent as text or a list, a flag other than 0/1, and counts or sizes a run could
    not hold get a 422 naming the parameter, and nothing is stored."""
    cases = [("morimoto2003", {"dt": "0.002"}, "parameter 'dt' must be a number, got \"0.002\""),
             ("morimoto2003", {"P": [1, 2]}, "parameter 'P' must be a number"),
             ("morimoto2003", {"steps": True}, "parameter 'steps' must be a number"),
             ("morimoto2003", {"settle_steps": 1e9}, "'settle_steps' must be an integer in [1, 100000]"),
             ("morimoto2003", {"dt": 1e-12}, "'dt' must lie in [0.0001, 0.005]"),
             ("morimoto2003", {"swing_leg": 7}, "'swing_leg' must be 0 or 1"),
             ("morimoto2003_swing_leg", {"start_hip_deg": [15, 0]}, "'start_hip_deg' must be a number"),
             ("morimoto2003_swing_leg", {"trials": 1e9}, "'trials' must be an integer in [1, 1000]"),
             ("morimoto2003_swing_leg", {"second_order": 3}, "'second_order' must be 0 or 1"),
             # found by probing (2026-12-25): the value read as Python wrote it, "got True"
             ("morimoto2003_swing_leg", {"second_order": True}, "'second_order' must be a number, got true"),
             ("anjidani2017", {"rollouts": 10**6}, "'rollouts' must be an integer in [2, 1000]"),
             ("anjidani2017", {"restarts": 10**6}, "'restarts' must be an integer in [1, 100]"),
             ("anjidani2017", {"scenarios": ["G1", "G1"]}, "names ['G1'] more than once")]
    with sqlite_service.client() as http:
        before = len(http.get("/v1/jobs").json()["jobs"])
        for name, params, reason in cases:
            response = http.post("/v1/jobs", json={"kind": "experiment", "name": name,
                                                   "params": params})
            assert response.status_code == 422, (name, params, response.text)
            assert reason in str(response.json()["detail"]), (name, params, response.text)
        assert len(http.get("/v1/jobs").json()["jobs"]) == before


def test_fig3_4_experiment_runs_as_a_job_with_its_summary_keys(sqlite_service):
    params = {"speed": 5.0, "apex_height": 1.0, "mass": 80.0, "leg_length": 1.0,
              "stiffness": 20000.0, "apex_divisions": 11, "angle_divisions": 99}
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_fig3_4",
                                               "params": params})
        assert response.status_code == 202, response.text
        job = wait_status(http, response.json()["id"], {"succeeded", "failed"})
        assert job["status"] == "succeeded", job["error"]
        assert job["result"]["mean_abs_deg"] < 0.59 and job["result"]["sd_abs_deg"] < 0.38
        assert {a["name"] for a in job["artifacts"]} == {"value", "dp_angle_deg", "deadbeat_angle_deg"}
        bad = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_fig3_4",
                                          "params": {"apex_low": 1.5}})
        assert bad.status_code == 422 and "between" in bad.text


BIPED_COARSE = {"flight_z_divisions": 7, "alpha_deg_divisions": 11, "leg_divisions": 5,
                "step_divisions": 8, "x_dot_low": 0.0, "x_dot_divisions": 21,
                "z_dot_divisions": 21, "max_rounds": 25, "tolerance": 1e-4}


def test_biped_basins_run_through_a_worker_and_their_alpha_90_slice_can_be_read(sqlite_service):
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_basins",
                                               "params": BIPED_COARSE})
        assert response.status_code == 202, response.text
        job = wait_status(http, response.json()["id"], {"succeeded", "failed"}, timeout=600)
        assert job["status"] == "succeeded", job["error"]
        summary = job["result"]
        for key in ("walking_basin_states", "running_basin_states", "overlap_states"):
            assert summary[key] > 0
        assert job["progress"]["solve"] == "running"     # the last of its two solves
        assert 0 < summary["overlap_fraction"] <= 1
        names = {a["name"] for a in job["artifacts"]}
        assert {"running_time_alpha90", "walking_value_double", "walk_to_run"} <= names
        sliced = http.get(f"/v1/jobs/{job['id']}/artifacts/running_time_alpha90/slice",
                          params={"axes": "x_dot,z_dot"})
        assert sliced.status_code == 200, sliced.text
        body = sliced.json()
        assert len(body["values"]) == 21 and len(body["values"][0]) == 21

        fit = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_fit",
                                          "params": {"job": job["id"], "gait": "walking",
                                                     "max_terms": 2, "samples": 2000}})
        assert fit.status_code == 202, fit.text
        fitted = wait_status(http, fit.json()["id"], {"succeeded", "failed"}, timeout=300)
        assert fitted["status"] == "succeeded", fitted["error"]
        assert [row["size"] for row in fitted["result"]["double"]["table"]] == [1, 2]
        for params, reason in (({"job": "no-such-job"}, "does not exist"),
                               ({"job": job["id"], "gait": "policy"}, "has no artifact")):
            bad = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_fit",
                                              "params": params})
            assert bad.status_code == 422 and reason in bad.text, bad.text
        # found by probing (2026-12-20): a fit of a job whose files were gone was queued and
        # failed in the worker; it is refused at submit now
        import shutil
        shutil.rmtree(next((sqlite_service.data_dir / "artifacts" / job["id"])
                           .rglob("walking_value_double.zarr")))
        bad = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_fit",
                                          "params": {"job": job["id"], "gait": "walking"}})
        assert bad.status_code == 422 and "cannot be read" in bad.text, bad.text


def test_bad_biped_specs_get_a_4xx_with_the_reason(sqlite_service):
    cases = [({"step_low": 0.1}, "triangle inequality"), ({"leg_high": 1.05}, "rest length"),
             ({"x_dot_high": 2.5}, "outside the grid"),
             ({"x_dot_divisions": 700, "z_dot_divisions": 700}, "too large"),
             ({"x_dot_divisions": 2000, "z_dot_divisions": 2000}, "a phase grid of 220,000,000")]
    with sqlite_service.client() as http:
        for params, reason in cases:
            response = http.post("/v1/jobs", json={"kind": "experiment",
                                                   "name": "martin2019_basins",
                                                   "params": {**BIPED_COARSE, **params}})
            assert response.status_code == 422, (params, response.text)
            assert reason in response.text, response.text


GAIT_EVENTS_SMALL = {"apex_z_divisions": 10, "alpha_deg_divisions": 7, "leg_divisions": 4,
                     "max_rounds": 15, "target": "running", "start_x_dot": 3.0,
                     "start_z": 1.0, "rollout_duration": 1.5}


def test_gait_event_policies_run_through_a_worker(sqlite_service):
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_gait_events",
                                               "params": GAIT_EVENTS_SMALL})
        assert response.status_code == 202, response.text
        job = wait_status(http, response.json()["id"], {"succeeded", "failed"}, timeout=600)
        assert job["status"] == "succeeded", job["error"]
        running = job["result"]["running"]
        assert running["basin_per_phase"]["single_start"] > 0
        assert running["rollout"]["reached_target"], running["rollout"]
        assert job["result"]["states_per_surface"] == {"flight_apex": 350, "single_start": 18620,
                                                       "single_apex": 980}
        artifacts = {a["name"]: a for a in job["artifacts"]}
        assert artifacts["running_policy_single_apex"]["shape"] == [7, 4, 35, 4]
        sliced = http.get(f"/v1/jobs/{job['id']}/artifacts/running_time_single_start/slice",
                          params={"axes": "x_dot,z_dot"})
        assert sliced.status_code == 200, sliced.text
        assert len(sliced.json()["values"]) == 35


def test_bad_gait_event_specs_get_a_4xx_with_the_reason(sqlite_service):
    cases = [({"leg_high": 1.05}, "rest length"), ({"target": "custom", "target_x_dot": 3.5},
                                                   "outside the grid"),
             ({"damping_low": 20.0}, "lower <= upper"), ({"cost": "speed"}, "speed"),
             ({"start_z": 0.5}, "outside the flight_apex grid"),
             ({"min_leg_length": 1.2}, "min_leg_length")]
    with sqlite_service.client() as http:
        for params, reason in cases:
            response = http.post("/v1/jobs", json={"kind": "experiment",
                                                   "name": "martin2019_gait_events",
                                                   "params": {**GAIT_EVENTS_SMALL, **params}})
            assert response.status_code == 422, (params, response.text)
            assert reason in response.text, response.text


def test_a_pendulum_recipe_whose_rollouts_exceed_the_budget_is_refused(sqlite_service):
    """Found by probing (2026-12-25): 1000 × 1000 rollout starts of 500 steps (about 24 GB of
    records) were accepted; the recipe counted no memory at all."""
    with sqlite_service.client() as http:
        big = http.post("/v1/jobs", json={"kind": "experiment", "name": "stilman2005_pendulum",
                                          "params": {"rollouts_theta": 1000,
                                                     "rollouts_velocity": 1000}})
        assert big.status_code == 422 and "experiment too large" in big.text, big.text
    from core.experiments import get_experiment
    experiment = get_experiment("stilman2005_pendulum")
    default = experiment.memory(experiment.validate({}))
    assert 1 << 20 < default < 64 << 20      # the defaults: a few MB
