"""A ``pi2`` job's spec is checked by the core before it is stored (422 naming the field), its
``continue_from`` must be a succeeded pi2 job, and cancelling a running learning ends it as
cancelled."""

import time

from tests.conftest import LINEAR_MIN_TIME, wait_status

TINY = {"kind": "pi2", "scenario": "flat", "updates": 2, "rollouts": 2, "steps": 30, "test_steps": 1}


def test_bad_pi2_specs_are_refused_with_the_field(sqlite_service):
    cases = [({"scenario": "moon"}, "unknown scenario 'moon'"),
             ({"model_error": "ME9"}, "unknown model error 'ME9'"),
             ({"theta": [[3.4, 3.3, 3.4]] * 3}, "'theta' must be 4 rows"),
             ({"theta": [[3.4, 3.3], [3.4]] * 2}, "theta's rows must have the same length"),
             ({"theta": [[3.4, 3.3, 3.4, 2.9]] * 4, "degree": 6}, "'degree' 6 does not match 'theta'"),
             ({"x0": [0.0, 1.0]}, "'x0' must be 10 numbers"),
             ({"x0": [1e300] + [0.0] * 9}, "'x0' must be finite, within ±100"),
             ({"theta": [[0.1] * 30] * 4}, "L in [1, 20]"),
             ({"v_des": 1e300}, "'v_des' must be at most 10"),
             ({"rho_init": 1e300}, "'rho_init' must be at most 1"),
             ({"seed": 2**64}, "seed"),
             ({"rho_init": -0.01}, "rho_init"),
             ({"rollouts": 1}, "rollouts"),
             ({"control_cost": -1.0}, "control_cost"),
             ({"update_rule": "pi3"}, "update_rule"),
             ({"learned_gait": "median"}, "learned_gait"),
             ({"learned_gait": "passing", "test_steps": 0}, "needs a test walk"),
             ({"steps": 2.5}, "steps"),
             ({"impact_dt": 0.1}, "'impact_dt' must lie in [dt/1000, dt]"),
             ({"impact_dt": 1e-9}, "'impact_dt' must lie in [dt/1000, dt]"),
             ({"test_impact_dt": 1.0}, "'test_impact_dt' must lie in [dt/1000, dt]"),
             ({"rollouts": 1000, "steps": 100_000}, "pi2 job too large"),
             ({"continue_from": "no-such-job"}, "continue_from: job no-such-job does not exist"),
             ({"continue_from": "x" * 100}, "continue_from"),
             ({"continue_from": ""}, "at least 1 character"),
             ({"learning_rate": 1.0}, "learning_rate")]
    with sqlite_service.client() as http:
        before = len(http.get("/v1/jobs").json()["jobs"])
        for change, reason in cases:
            response = http.post("/v1/jobs", json={**TINY, **change})
            assert response.status_code == 422, (change, response.text)
            assert reason in response.text, (change, response.text)
        assert len(http.get("/v1/jobs").json()["jobs"]) == before


def test_the_memory_refusal_names_the_part_that_needs_it(sqlite_service):
    # found by probing (2026-12-19): a test walk at dt 1e-9 needs 402 GiB, and the message
    # named only the 2 × 5 rollouts
    from api.validation import size
    from core.pi2.spec import record_parts, settings_from_spec

    fine = {**TINY, "dt": 1e-6, "impact_dt": 1e-6, "test_impact_dt": 1e-6, "steps": 5,
            "test_steps": 100, "rollouts": 2}
    parts = record_parts(settings_from_spec(fine))
    assert parts["test"] > 1000 * (parts["rollouts"] + parts["kept"])
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json=fine)
    assert response.status_code == 422
    assert f"{size(parts['test'])} for the test walk's" in response.text, response.text
    assert f"{size(parts['rollouts'])} for one update's rollout records" in response.text


def test_continue_from_must_be_a_succeeded_pi2_job(sqlite_service):
    with sqlite_service.client() as http:
        dp = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        assert wait_status(http, dp, {"succeeded", "failed"})["status"] == "succeeded"
        response = http.post("/v1/jobs", json={**TINY, "continue_from": dp})
        assert response.status_code == 422
        assert f"job {dp} is a dp job, not a pi2 job" in response.text

        # a queued or running pi2 job is not finished yet
        first = http.post("/v1/jobs", json={**TINY, "updates": 100_000}).json()["id"]
        response = http.post("/v1/jobs", json={**TINY, "continue_from": first})
        assert response.status_code == 422
        assert f"job {first} is" in response.text and "it must have succeeded" in response.text
        http.post(f"/v1/jobs/{first}/cancel")
        assert wait_status(http, first, {"cancelled", "failed", "succeeded"}, 60)["status"] == "cancelled"
        response = http.post("/v1/jobs", json={**TINY, "continue_from": first})
        assert response.status_code == 422 and "is cancelled" in response.text
        # the source's gait and x0 replace theta and x0: giving both is a contradiction
        response = http.post("/v1/jobs", json={**TINY, "continue_from": first,
                                               "theta": [[3.4, 3.3, 3.4, 2.9]] * 4})
        assert response.status_code == 422 and "leave out 'theta' and 'x0'" in response.text


def test_cancel_running_learning(sqlite_service):
    with sqlite_service.client() as http:
        job_id = http.post("/v1/jobs", json={**TINY, "updates": 100_000}).json()["id"]
        deadline = time.monotonic() + 120
        while True:
            job = http.get(f"/v1/jobs/{job_id}").json()
            if job["status"] == "running" and (job["progress"] or {}).get("update", 0) > 3:
                break
            assert job["status"] in ("queued", "running"), job
            assert time.monotonic() < deadline, f"never got running: {job}"
            time.sleep(0.2)
        assert set(job["progress"]) >= {"update", "cost", "rho"}
        http.post(f"/v1/jobs/{job_id}/cancel")
        job = wait_status(http, job_id, {"cancelled", "succeeded", "failed"}, timeout=30)
        assert job["status"] == "cancelled", job
        assert job["error"].startswith("cancelled after") and job["progress"]["update"] > 3
        assert job["artifacts"] == []

        # the worker goes on with the next job
        again = http.post("/v1/jobs", json=TINY).json()["id"]
        assert wait_status(http, again, {"succeeded", "failed"})["status"] == "succeeded"
