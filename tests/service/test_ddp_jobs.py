"""A ``ddp`` job runs DDP or minimax DDP in the worker and stores the trajectory, gains and
value expansion; bad specs get a 422 that names the problem."""

import io
import math

import numpy as np

from tests.conftest import wait_status

SWING = {"kind": "ddp", "model": "swing_leg", "method": "minimax", "dt": 0.001, "steps": 300,
         "x0": [math.radians(15), 0.0, 0.0, 0.0],
         "x_goal": [math.radians(-20), math.radians(20), 0.0, 0.0],
         "P": [0.1] * 4, "R": [10.0, 10.0], "P_N": [5000.0, 5000.0, 10.0, 10.0], "G": [20.0, 20.0],
         "raise_G": True}   # the paper's G has no saddle at the last two steps


def _array(http, job, name):
    return np.load(io.BytesIO(http.get(f"/v1/jobs/{job['id']}/artifacts/{name}").content))


def test_a_minimax_ddp_job_reaches_the_goal_posture(sqlite_service):
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json=SWING)
        assert response.status_code == 202, response.text
        job = wait_status(http, response.json()["id"], {"succeeded", "failed"}, timeout=600)
        assert job["status"] == "succeeded", job["error"]
        summary = job["result"]
        assert summary["converged"] and summary["cost_final"] < 0.5 * summary["cost_initial"]
        shapes = {a["name"]: a["shape"] for a in job["artifacts"]}
        attrs = {a["name"]: a["attrs"] for a in job["artifacts"]}
        assert attrs["x"]["dt"] == attrs["u"]["dt"] == SWING["dt"]   # for plots against time
        assert shapes["x"] == [301, 4] and shapes["gains"] == [300, 2, 4]
        assert shapes["w"] == [300, 2] and shapes["value_xx"] == [301, 4, 4]
        x = _array(http, job, "x")
        # under its worst-case disturbance w, 55° from the goal at the start
        assert np.degrees(np.abs(x[-1, :2] - np.array(SWING["x_goal"][:2]))).sum() < 5.0
        costs = _array(http, job, "costs")
        assert len(costs) == summary["iterations"] + 1
        # a trajectory has no grid axes: no slice_url, and asking for a slice says why
        assert all(a["slice_url"] is None for a in job["artifacts"])
        cut = http.get(f"/v1/jobs/{job['id']}/artifacts/x/slice")
        assert cut.status_code == 422 and "no two grid axes" in cut.text and "format=npy" in cut.text
        assert cut.json()["detail"].startswith("'x' has")
        # the columns' units: angles, rates and torques
        axes = {a["name"]: a["axes"] for a in job["artifacts"]}
        assert axes["x"][1]["units"] == ["rad", "rad", "rad/s", "rad/s"]
        assert axes["u"][1]["units"] == axes["w"][1]["units"] == ["N*m", "N*m"]
        # V_xx's two state axes have names of their own, so that either can be named
        assert [a["name"] for a in axes["value_xx"]] == ["step", "state", "state_column"]


def test_bad_ddp_specs_are_refused_with_the_reason(sqlite_service):
    cases = [({"model": "hexapod"}, "unknown DDP model"), ({"R": [10.0]}, "'R' needs 2"),
             ({"P_N": [[1.0, 0.0], [0.0, 1.0]]}, "4×4"), ({"R": [10.0, -1.0]}, "positive definite"),
             ({"x0": [0.0, 0.0]}, "'x0' needs 4"), ({"G": None}, "needs the disturbance weight"),
             ({"params": {"thigh_mass": -1.0}}, "positive"),
             ({"method": "ddp", "G": None, "raise_G": True}, "'raise_G' needs a disturbance weight"),
             ({"method": "ddp"}, "'G' weighs the disturbance of minimax DDP"),
             ({"P": [1e308] * 4}, "'P' must hold finite numbers within ±1e+12"),
             ({"P": [[1, 0, 0, 0], [0, 1], [0, 0, 1, 0], [1]]}, "'P' must be a regular (not ragged)"),
             ({"x0": [1e300, 0, 0, 0]}, "'x0' must hold finite numbers within ±1000"),
             ({"dt": 10.0}, "dt"),
             ({"x_ref": [[0.0] * 4] * 301}, "or 'x_ref', not both"),
             ({"params": {"thigh_mass": "abc"}}, "model parameter 'thigh_mass' must be a number"),
             ({"params": {"thigh_mass": [1, 2]}}, "model parameter 'thigh_mass' must be a number"),
             ({"params": {"wings": 2}}, "has no parameter 'wings'"),
             ({"params": {"thigh_mass": 1e308}}, "'thigh_mass' must lie within"),
             # found by probing the API (2026-12-14): a 500, or text and flags read as numbers
             ({"params": {"thigh_mass": 10**400}}, "'thigh_mass' must lie within"),
             ({"dt": "0.001"}, "dt"), ({"steps": True}, "steps"), ({"x0": [True, 0, 0, 0]}, "x0"),
             ({"second_order": "off"}, "second_order"), ({"P": ["1", "1", "1", "1"]}, "P")]
    with sqlite_service.client() as http:
        for change, reason in cases:
            response = http.post("/v1/jobs", json={**SWING, **change})
            assert response.status_code == 422, (change, response.text)
            assert reason in response.text, response.text
