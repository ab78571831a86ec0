"""Cancelling a running solve stops it within seconds; a job that fails is recorded as failed
and the worker keeps serving."""

import re
import time

from storage import jobs
from storage.db import session_for
from storage.queue import enqueue
from tests.conftest import DIVERGING, LINEAR_MIN_TIME, start_service, wait_status

# Slow to converge on purpose: γ close to 1 and a tight tolerance mean ~10⁵ sweeps.
LONG_SOLVE = {**LINEAR_MIN_TIME,
              "grid": {"lower": [-3, -3], "upper": [3, 3], "divisions": [301, 301]},
              "cost": {"type": "discounted", "gamma": 0.99995}, "dt": 0.01,
              "tolerance": 1e-12, "max_iterations": 10_000_000}


def test_cancel_running_solve(service):
    with service.client() as http:
        job_id = http.post("/v1/jobs", json=LONG_SOLVE).json()["id"]
        deadline = time.monotonic() + 60
        while True:
            job = http.get(f"/v1/jobs/{job_id}").json()
            if job["status"] == "running" and (job["progress"] or {}).get("iteration", 0) > 5:
                break
            assert job["status"] in ("queued", "running"), job
            assert time.monotonic() < deadline, f"never got running: {job}"
            time.sleep(0.2)
        cancelled_at = time.monotonic()
        response = http.post(f"/v1/jobs/{job_id}/cancel")
        assert response.status_code == 200 and response.json()["cancel_requested"] is True
        job = wait_status(http, job_id, {"cancelled", "succeeded", "failed"}, timeout=15)
        assert job["status"] == "cancelled", job
        assert time.monotonic() - cancelled_at < 5
        assert job["finished_at"] is not None and job["progress"]["iteration"] > 5

        # The same worker takes the next job.
        again = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        assert wait_status(http, again, {"succeeded", "failed"})["status"] == "succeeded"


def test_cancel_queued_job_is_immediate(sqlite_service):
    with sqlite_service.client() as http:
        blocker = http.post("/v1/jobs", json=LONG_SOLVE).json()["id"]
        queued = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        job = http.post(f"/v1/jobs/{queued}/cancel").json()
        assert job["status"] == "cancelled"
        http.post(f"/v1/jobs/{blocker}/cancel")
        assert wait_status(http, blocker, {"cancelled", "failed", "succeeded"}, 30)["status"] == "cancelled"
        assert http.get(f"/v1/jobs/{queued}").json()["started_at"] is None
        # it says why, as a job cancelled while running does (it said null)
        assert http.get(f"/v1/jobs/{queued}").json()["error"] == "cancelled before it started"
        assert http.post("/v1/jobs/does-not-exist/cancel").status_code == 404


def test_failing_job_is_marked_failed_and_service_stays_up(service):
    # A spec that was valid when stored but no longer runs: its model was removed from the
    # code between submit and run (a rollback). The worker must record the error and go on.
    spec = {**LINEAR_MIN_TIME, "model": {"name": "retired_model", "params": {}}}
    with session_for(service.database_url) as session:
        job = jobs.create(session, "dp", spec, "0" * 64)
    enqueue(service.broker_url, service.queue, job.id)
    with service.client() as http:
        failed = wait_status(http, job.id, {"failed", "succeeded"})
        assert failed["status"] == "failed"
        assert "retired_model" in failed["error"] and "ValueError" in failed["error"]
        assert failed["artifacts"] == []
        missing = http.get(f"/v1/jobs/{job.id}/artifacts/value")
        assert missing.status_code == 404 and missing.json()["detail"].endswith(
            "has no artifact 'value' (it failed: such a job keeps none)")
        nearest = http.get(f"/v1/jobs/{job.id}/library/nearest", params={"state": "1,1,0"})
        assert nearest.status_code == 404 and "holds no motion library (it failed" in nearest.text
        assert http.get("/v1/health").status_code == 200
        ok = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        assert wait_status(http, ok, {"succeeded", "failed"})["status"] == "succeeded"



def test_a_diverging_solve_submitted_over_http_fails_with_its_reason(sqlite_service):
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json=DIVERGING)
        assert response.status_code == 202, response.text
        failed = wait_status(http, response.json()["id"], {"failed", "succeeded"})
        assert failed["status"] == "failed"
        assert "SolveDiverged" in failed["error"] and "infinite or NaN" in failed["error"]
        assert failed["artifacts"] == []


def test_cancel_running_walking_recipe_stops_inside_its_designs(sqlite_service):
    """morimoto2003 reports its stages; a cancel stops it at the design's next iteration.
    Left alone these settings would run for many minutes (1000 iterations per design)."""
    spec = {"kind": "experiment", "name": "morimoto2003",
            "params": {"max_iterations": 1000}}
    with sqlite_service.client() as http:
        job_id = http.post("/v1/jobs", json=spec).json()["id"]
        deadline = time.monotonic() + 180
        while True:
            job = http.get(f"/v1/jobs/{job_id}").json()
            if job["status"] == "running" and (job["progress"] or {}).get("stage_index", 0) >= 2:
                break
            assert job["status"] in ("queued", "running"), job
            assert time.monotonic() < deadline, f"never reached a design: {job}"
            time.sleep(0.2)
        assert job["progress"]["stages"] == 13 and job["progress"]["stage"]
        http.post(f"/v1/jobs/{job_id}/cancel")
        job = wait_status(http, job_id, {"cancelled", "succeeded", "failed"}, timeout=60)
        assert job["status"] == "cancelled", job
        assert re.match(r"cancelled in stage [23] of 13 \(the (ddp|minimax) design\): after \d+ "
                        r"iterations?$", job["error"]), job["error"]
        assert job["artifacts"] == []


def test_a_job_past_the_run_time_limit_is_stopped_and_failed(tmp_path):
    """STRIDER_MAX_RUN_S stops a job like a cancel and records why; the worker goes on."""
    service = start_service(tmp_path / "limited", env={"STRIDER_MAX_RUN_S": "3"})
    try:
        with service.client() as http:
            started = time.monotonic()
            job_id = http.post("/v1/jobs", json=LONG_SOLVE).json()["id"]
            job = wait_status(http, job_id, {"cancelled", "succeeded", "failed"}, timeout=60)
            assert job["status"] == "failed", job
            assert job["error"].startswith("stopped at the run-time limit of 3 s (STRIDER_MAX_RUN_S)")
            assert "cancelled after" in job["error"] and job["progress"]["iteration"] > 5
            assert job["artifacts"] == [] and time.monotonic() - started < 30
            short = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
            assert wait_status(http, short, {"succeeded", "failed"})["status"] == "succeeded"
    finally:
        service.stop()
