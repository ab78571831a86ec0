"""The issue's linear min-time example, submitted over HTTP and solved by a real worker,
on both backends: embedded (SQLite + SQL broker) and Postgres + Redis."""

import io

import numpy as np
import pytest

from tests.conftest import LINEAR_MIN_TIME, wait_status


def test_linear_min_time_end_to_end(service):
    with service.client() as http:
        response = http.post("/v1/jobs", json=LINEAR_MIN_TIME)
        assert response.status_code == 202, response.text
        accepted = response.json()
        assert accepted["status"] == "queued"
        job = wait_status(http, accepted["id"], {"succeeded", "failed"})
        assert job["status"] == "succeeded", job["error"]

        progress = job["progress"]
        assert progress["iteration"] == job["result"]["iterations"] > 1
        assert progress["residual"] < LINEAR_MIN_TIME["tolerance"]
        result = job["result"]
        assert result["converged"] is True
        assert result["states"] == 41 * 41
        assert result["backups_per_s"] > 0 and result["wall_s"] > 0
        assert result["spec_hash"] == job["spec_hash"] and result["code_version"]
        assert {a["name"] for a in job["artifacts"]} == {"value", "policy", "basin", "time"}

        raw = http.get(f"/v1/jobs/{job['id']}/artifacts/value", params={"format": "npy"})
        assert raw.headers["content-type"] == "application/octet-stream"
        value = np.load(io.BytesIO(raw.content))
        assert value.shape == (41, 41) and value.dtype == np.float32
        # Kruzkov value: 0 on the target at the origin, strictly between 0 and 1 in the basin.
        assert value[20, 20] == 0.0
        assert 0.0 < value[30, 20] < 1.0

        cut = http.get(f"/v1/jobs/{job['id']}/artifacts/value/slice", params={"axes": "1,0"}).json()
        assert len(cut["values"]) == 41 and len(cut["values"][0]) == 41
        np.testing.assert_array_equal(np.array(cut["values"], dtype=np.float32), value.T)
        np.testing.assert_allclose(cut["coords"]["x"], np.linspace(-3, 3, 41))
        assert cut["min"] == float(value.min()) and cut["max"] == float(value.max())

        as_json = http.get(f"/v1/jobs/{job['id']}/artifacts/basin", params={"format": "json"}).json()
        basin = np.load(io.BytesIO(http.get(f"/v1/jobs/{job['id']}/artifacts/basin").content))
        np.testing.assert_array_equal(np.array(as_json["data"]), basin)
        assert basin[20, 20] == 1

        # Time to the target is infinite outside the basin: null in JSON, inf in the npy.
        time_npy = np.load(io.BytesIO(http.get(f"/v1/jobs/{job['id']}/artifacts/time").content))
        time_cut = http.get(f"/v1/jobs/{job['id']}/artifacts/time/slice").json()
        nulls = np.array([[v is None for v in row] for row in time_cut["values"]])
        assert nulls.any() and not nulls.all()
        np.testing.assert_array_equal(nulls, ~np.isfinite(time_npy))
        np.testing.assert_array_equal(nulls, basin == 0)
        assert time_cut["max"] == float(time_npy[np.isfinite(time_npy)].max())

        listed = http.get("/v1/jobs", params={"status": "succeeded", "kind": "dp"}).json()["jobs"]
        assert job["id"] in [j["id"] for j in listed]
        queued = http.get("/v1/jobs", params={"status": "queued"}).json()["jobs"]
        assert job["id"] not in [j["id"] for j in queued]


def test_slice_of_policy_by_axis_names(sqlite_service):
    with sqlite_service.client() as http:
        job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        job = wait_status(http, job_id, {"succeeded", "failed"})
        assert job["status"] == "succeeded", job["error"]
        names = [a["name"] for a in job["artifacts"][0]["axes"]]
        policy = np.load(io.BytesIO(http.get(f"/v1/jobs/{job_id}/artifacts/policy").content))
        assert policy.shape == (41, 41, 1)
        cut = http.get(f"/v1/jobs/{job_id}/artifacts/policy/slice",
                       params={"axes": f"{names[0]},{names[1]}"}).json()
        np.testing.assert_array_equal(np.array(cut["values"], dtype=np.float32), policy[:, :, 0])
        assert set(np.unique(policy)) <= {-1.0, 0.0, 1.0}
        bad = http.get(f"/v1/jobs/{job_id}/artifacts/policy/slice", params={"axes": "0,nope"})
        assert bad.status_code == 422 and "nope" in bad.text
        twice = http.get(f"/v1/jobs/{job_id}/artifacts/policy/slice?axes=0,1&axes=1,0")
        assert twice.status_code == 422 and "axes: given more than once" in twice.text
        for odd in ("+1,0", "\u0661,0"):          # int() reads both as 1 (an Arabic-Indic one)
            bad = http.get(f"/v1/jobs/{job_id}/artifacts/policy/slice", params={"axes": odd})
            assert bad.status_code == 422 and "neither an axis index nor a name" in bad.text
        assert http.get(f"/v1/jobs/{job_id}/artifacts/nothing").status_code == 404
        listed = http.get(f"/v1/jobs/{job_id}/artifacts").json()
        assert [a["name"] for a in listed] == [a["name"] for a in job["artifacts"]]

        # Files deleted behind the catalogue's back: a clear 410, not a server error.
        import shutil
        shutil.rmtree(next((sqlite_service.data_dir / "artifacts" / job_id).rglob("basin.zarr")))
        gone = http.get(f"/v1/jobs/{job_id}/artifacts/basin/slice")
        assert gone.status_code == 410 and "missing" in gone.json()["detail"]
        assert http.get(f"/v1/jobs/{job_id}/artifacts/basin").status_code == 410



def test_a_bad_axis_name_in_at_is_blamed_on_at():
    # found by probing (2026-12-20): at=zz:0.5 answered "axes: 'zz' is neither …"
    from fastapi import HTTPException

    from api.routes.artifacts import _fixed_coordinates

    axes = [{"name": n, "lower": 0.0, "upper": 1.0, "divisions": 3} for n in ("x", "y", "z")]
    assert _fixed_coordinates("z:0.5", axes, [2]) == {2: 0.5}
    for at in ("zz:0.5", "2::0.5"):
        with pytest.raises(HTTPException) as refused:
            _fixed_coordinates(at, axes, [2])
        assert refused.value.detail.startswith("at: ")
