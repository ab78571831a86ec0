"""The worker registry: the SQL rows on both databases, then real worker processes that
appear in /v1/workers and /v1/health, show the job they run, and leave when stopped or killed."""

import signal
import time
from datetime import timedelta

import pytest
from sqlalchemy import update

from storage import jobs, worker_registry
from storage.models import Worker, utcnow
from tests.conftest import LINEAR_MIN_TIME, start_service, wait_status
from tests.service.test_resume import MEDIUM_SOLVE


def age(session, name, seconds):
    session.execute(update(Worker).where(Worker.name == name)
                    .values(beat_at=utcnow() - timedelta(seconds=seconds)))
    session.commit()


def test_a_beating_worker_is_live_until_its_beat_goes_stale(session):
    worker_registry.beat(session, "w1", host="h", pid=10, queue="q", state="starting")
    [row] = worker_registry.live(session, stale_s=60)
    assert (row["name"], row["state"], row["pid"], row["job_id"]) == ("w1", "starting", 10, None)
    started = row["started_at"]
    worker_registry.beat(session, "w1", host="h", pid=10, queue="q", state="ready")
    [row] = worker_registry.live(session, stale_s=60)
    assert row["state"] == "ready" and row["started_at"] == started
    age(session, "w1", 120)
    assert worker_registry.live(session, stale_s=60) == []
    assert worker_registry.prune(session, older_than_s=60) == 1
    assert session.query(Worker).count() == 0


def test_a_new_process_under_an_old_name_starts_afresh_and_removal_is_its_own(session):
    worker_registry.beat(session, "w", host="h", pid=1, queue="q", state="ready")
    age(session, "w", 30)
    worker_registry.beat(session, "w", host="h", pid=2, queue="q", state="starting")
    [row] = worker_registry.live(session, stale_s=60)
    assert (row["pid"], row["state"]) == (2, "starting")
    assert utcnow() - row["started_at"] < timedelta(seconds=10)   # not the old process's start
    worker_registry.remove(session, "w", pid=1)                   # the old process's exit
    assert len(worker_registry.live(session, stale_s=60)) == 1
    worker_registry.remove(session, "w", pid=2)
    assert worker_registry.live(session, stale_s=60) == []


def test_live_workers_show_their_running_job_and_only_their_queue(session):
    worker_registry.beat(session, "a", host="h", pid=1, queue="q", state="ready")
    worker_registry.beat(session, "b", host="h", pid=2, queue="q", state="ready")
    worker_registry.beat(session, "c", host="h", pid=3, queue="other", state="ready")
    job_id = jobs.create(session, "dp", {}, "h").id
    assert jobs.claim(session, job_id, "b", "v1", stale_s=60)
    found = {w["name"]: w["job_id"] for w in worker_registry.live(session, 60, queue="q")}
    assert found == {"a": None, "b": job_id}
    assert jobs.finish(session, job_id, "b", "succeeded")
    assert all(w["job_id"] is None for w in worker_registry.live(session, 60))


@pytest.fixture(scope="module")
def bare_service(tmp_path_factory):
    service = start_service(tmp_path_factory.mktemp("strider-registry"), workers=0, env={
        "STRIDER_HEARTBEAT_STALE_S": "3", "STRIDER_REENQUEUE_AFTER_S": "2"})
    yield service
    service.stop()


def wait_for_workers(http, predicate, timeout=120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        workers = http.get("/v1/workers").json()["workers"]
        if predicate(workers):
            return workers
        time.sleep(0.2)
    raise AssertionError(f"workers never matched: {workers}")


def test_workers_appear_show_their_job_and_leave(bare_service):
    with bare_service.client() as http:
        assert http.get("/v1/workers").json() == {"workers": []}
        health = http.get("/v1/health").json()
        assert health["status"] == "ok" and health["workers"] == {"ready": 0, "starting": 0}
        assert "no worker is ready" in health["warning"]

        proc = bare_service.start_worker()
        [worker] = wait_for_workers(http, lambda ws: [w["state"] for w in ws] == ["ready"])
        assert worker["pid"] == proc.pid and worker["queue"] == bare_service.queue
        health = http.get("/v1/health").json()
        assert health["workers"] == {"ready": 1, "starting": 0} and "warning" not in health

        job_id = http.post("/v1/jobs", json=MEDIUM_SOLVE).json()["id"]
        [worker] = wait_for_workers(http, lambda ws: ws and ws[0]["job_id"] == job_id)
        assert http.get(f"/v1/jobs/{job_id}").json()["worker"] == worker["name"]
        http.post(f"/v1/jobs/{job_id}/cancel")
        wait_status(http, job_id, {"cancelled"})

        proc.send_signal(signal.SIGTERM)        # a graceful stop takes the row with it
        proc.wait(timeout=30)
        assert http.get("/v1/workers").json() == {"workers": []}


def test_a_killed_worker_drops_out_after_the_stale_limit(bare_service):
    with bare_service.client() as http:
        proc = bare_service.start_worker()
        wait_for_workers(http, lambda ws: [w["pid"] for w in ws] == [proc.pid])
        proc.kill()
        proc.wait()
        killed = time.monotonic()
        wait_for_workers(http, lambda ws: ws == [], timeout=30)
        assert time.monotonic() - killed < 3 + 1.5     # the stale limit, plus a beat's slack
        job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        assert "no worker is ready" in http.get("/v1/health").json()["warning"]
        assert http.get(f"/v1/jobs/{job_id}").json()["status"] == "queued"
        bare_service.start_worker()               # the queued job runs once one starts
        assert wait_status(http, job_id, {"succeeded", "failed"})["status"] == "succeeded"
    bare_service.stop_workers()
