"""A worker that dies or is stopped mid-solve loses nothing: the job is claimed again and
resumes from its checkpoint on another worker."""

import os
import signal
import time

import pytest

from storage import jobs
from storage.db import session_for
from tests.conftest import LINEAR_MIN_TIME, start_service, wait_status

# About 3500 sweeps (~7 s) of a 201² grid: long enough to be interrupted, short enough to finish.
MEDIUM_SOLVE = {**LINEAR_MIN_TIME,
                "grid": {"lower": [-3, -3], "upper": [3, 3], "divisions": [201, 201]},
                "dt": 0.002, "tolerance": 1e-7, "max_iterations": 1_000_000}


@pytest.fixture(scope="module")
def fast_recovery(tmp_path_factory):
    service = start_service(tmp_path_factory.mktemp("strider-resume"), workers=0, env={
        "STRIDER_HEARTBEAT_STALE_S": "3", "STRIDER_CHECKPOINT_EVERY_S": "0.5",
        "STRIDER_REENQUEUE_AFTER_S": "2", "STRIDER_MAX_RETRIES": "1"})
    yield service
    service.stop()


@pytest.fixture
def recovery(fast_recovery):
    yield fast_recovery
    fast_recovery.stop_workers()  # each test starts from a service without workers


def run_until_checkpointed(service, http):
    worker = service.start_worker()
    job_id = http.post("/v1/jobs", json=MEDIUM_SOLVE).json()["id"]
    checkpoint = service.data_dir / "artifacts" / job_id / "checkpoint.npz"
    deadline = time.monotonic() + 300                 # the worker loads its kernels first
    while not checkpoint.exists():
        job = http.get(f"/v1/jobs/{job_id}").json()
        assert job["status"] in ("queued", "running"), job
        assert time.monotonic() < deadline, "no checkpoint written"
        time.sleep(0.2)
    time.sleep(0.3)
    return worker, job_id


def pause_outside_a_write(proc, database):
    """SIGSTOP ``proc``, but not while it holds SQLite's write lock (it writes a few times a
    second): paused inside a write it would block every other writer for good."""
    import sqlite3
    for _ in range(50):
        os.kill(proc.pid, signal.SIGSTOP)
        probe = sqlite3.connect(database, timeout=0.5, isolation_level=None)
        try:
            probe.execute("BEGIN IMMEDIATE")
            probe.execute("ROLLBACK")
            return
        except sqlite3.OperationalError:             # "database is locked": by the paused one
            os.kill(proc.pid, signal.SIGCONT)
            time.sleep(0.05)
        finally:
            probe.close()
    raise AssertionError("the worker held the database's write lock at every try")


def wait_gone(path, timeout=10):
    """A worker removes its files just after it commits the job's outcome."""
    deadline = time.monotonic() + timeout
    while path.exists():
        assert time.monotonic() < deadline, f"{path} is still there"
        time.sleep(0.1)


def finish_on_a_new_worker(service, http, job_id, first_worker_name):
    service.start_worker()
    job = wait_status(http, job_id, {"succeeded", "failed", "cancelled"})
    assert job["status"] == "succeeded", job
    assert job["result"]["resumed_from"] > 0
    assert job["attempts"] == 2 and job["worker"] != first_worker_name
    assert job["result"]["converged"] is True
    wait_gone(service.data_dir / "artifacts" / job_id / "checkpoint.npz")


def test_killed_worker_job_resumes_from_checkpoint(recovery):
    with recovery.client() as http:
        worker, job_id = run_until_checkpointed(recovery, http)
        first = http.get(f"/v1/jobs/{job_id}").json()["worker"]
        os.kill(worker.pid, signal.SIGKILL)
        worker.wait()
        assert http.get(f"/v1/jobs/{job_id}").json()["status"] == "running"  # until the heartbeat goes stale
        finish_on_a_new_worker(recovery, http, job_id, first)


def test_stopped_worker_hands_its_job_back(recovery):
    with recovery.client() as http:
        worker, job_id = run_until_checkpointed(recovery, http)
        first = http.get(f"/v1/jobs/{job_id}").json()["worker"]
        worker.terminate()  # SIGTERM: Celery's warm shutdown
        assert worker.wait(timeout=15) == 0
        assert http.get(f"/v1/jobs/{job_id}").json()["status"] == "queued"
        # and sent again by the worker itself: found by probing (2026-12-25), it waited for the
        # API's resend loop, up to STRIDER_REENQUEUE_AFTER_S, while another worker sat idle
        with session_for(recovery.database_url) as session:
            assert jobs.get(session, job_id).enqueued_at is not None
        logs = "".join(p.read_text() for p in recovery.data_dir.glob("worker-*.log"))
        assert f"job {job_id} sent again for another worker" in logs
        finish_on_a_new_worker(recovery, http, job_id, first)


# A biped policy solve of ~60 rounds on a coarse grid (~0.3 s a round): each experiment solve
# checkpoints under its own key.
BIPED_SOLVE = {"kind": "experiment", "name": "martin2019_biped_policy", "params": {
    "flight_z_divisions": 7, "alpha_deg_divisions": 11, "leg_divisions": 5, "step_divisions": 8,
    "x_dot_low": 0.0, "x_dot_divisions": 21, "z_dot_divisions": 21, "max_rounds": 60,
    "tolerance": 1e-9, "rollout_duration": 0.5}}


def test_killed_worker_biped_experiment_resumes_its_solve(recovery):
    with recovery.client() as http:
        worker = recovery.start_worker()
        job_id = http.post("/v1/jobs", json=BIPED_SOLVE).json()["id"]
        checkpoint = recovery.data_dir / "artifacts" / job_id / "checkpoint-policy.npz"
        deadline = time.monotonic() + 120
        while not checkpoint.exists():
            assert http.get(f"/v1/jobs/{job_id}").json()["status"] in ("queued", "running")
            assert time.monotonic() < deadline, "no checkpoint written"
            time.sleep(0.2)
        time.sleep(0.5)
        first = http.get(f"/v1/jobs/{job_id}").json()["worker"]
        os.kill(worker.pid, signal.SIGKILL)
        worker.wait()
        recovery.start_worker()
        job = wait_status(http, job_id, {"succeeded", "failed", "cancelled"}, timeout=300)
        assert job["status"] == "succeeded", job
        assert job["worker"] != first and job["attempts"] == 2
        assert 0 < job["result"]["resumed_from"] < 60 and job["result"]["rounds"] == 60
        wait_gone(checkpoint)


TAKEN_OVER = "was taken over by another worker"


def test_a_paused_worker_that_lost_its_job_writes_nothing(recovery):
    """Found by probing (2026-12-19): a worker paused past the stale limit (SIGSTOP: a VM
    pause, a long database outage) ran on after another worker had finished its job, rewrote
    that job's artifacts in place, and a reader got 410s; killed mid-rewrite, it left a
    succeeded job without an array. Each attempt now writes into its own folder, and a worker
    whose heartbeat finds the job taken over stops and writes nothing."""
    with recovery.client() as http:
        paused, job_id = run_until_checkpointed(recovery, http)
        first = http.get(f"/v1/jobs/{job_id}").json()["worker"]
        log = recovery.data_dir / "worker-0.log"              # the paused one's (appended to)
        said = log.read_text().count(TAKEN_OVER)
        pause_outside_a_write(paused, recovery.data_dir / "strider.sqlite")
        try:
            time.sleep(3.5)                               # past STRIDER_HEARTBEAT_STALE_S
            finish_on_a_new_worker(recovery, http, job_id, first)
            value = http.get(f"/v1/jobs/{job_id}/artifacts/value").content
            folder = recovery.data_dir / "artifacts" / job_id
            wait_gone(folder / "checkpoint.npz")         # removed just after the job's commit
            assert sorted(p.name for p in folder.iterdir()) == ["attempt-2"]
        finally:
            os.kill(paused.pid, signal.SIGCONT)
        deadline = time.monotonic() + 30
        while log.read_text().count(TAKEN_OVER) == said:
            assert time.monotonic() < deadline, log.read_text()[-2000:]
            time.sleep(0.2)
        job = http.get(f"/v1/jobs/{job_id}").json()
        assert (job["status"], job["attempts"]) == ("succeeded", 2)
        assert http.get(f"/v1/jobs/{job_id}/artifacts/value").content == value
        assert sorted(p.name for p in folder.iterdir()) == ["attempt-2"]
        assert paused.poll() is None                      # the worker itself lives on


def test_a_job_whose_workers_keep_dying_fails_after_its_retries(recovery):
    """A job that kills every worker it runs on (out of memory) would take them down one
    after another; after STRIDER_MAX_RETRIES (1 here) takeovers it fails instead."""
    with recovery.client() as http:
        first, job_id = run_until_checkpointed(recovery, http)
        os.kill(first.pid, signal.SIGKILL)
        first.wait()
        second = recovery.start_worker()
        deadline = time.monotonic() + 300             # the new worker loads its kernels first
        while http.get(f"/v1/jobs/{job_id}").json()["retries"] < 1:
            assert time.monotonic() < deadline, "the job was not taken over"
            time.sleep(0.2)
        os.kill(second.pid, signal.SIGKILL)
        second.wait()
        recovery.start_worker()                 # a live worker does not take it a third time
        job = wait_status(http, job_id, {"succeeded", "failed", "cancelled"})
        assert (job["status"], job["attempts"], job["retries"]) == ("failed", 2, 1), job
        assert "lost 2 time(s)" in job["error"] and "STRIDER_MAX_RETRIES=1" in job["error"]
        wait_gone(recovery.data_dir / "artifacts" / job_id)   # no partial files (removed
                                                              # just after the job's commit)
