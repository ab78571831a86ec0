"""The worker registry: the SQL rows on both databases, then real worker processes that
appear in /v1/workers and /v1/health, show the job they run, and leave when stopped or killed."""

import signal
import subprocess
import sys
import time
from datetime import timedelta
from pathlib import Path

import pytest
from sqlalchemy import update

from storage import jobs, worker_registry
from storage.models import Job, Worker, utcnow
from tests.conftest import LINEAR_MIN_TIME, ROOT, die_with_parent, start_service, wait_status
from tests.service.test_resume import MEDIUM_SOLVE


def age(session, pid, seconds):
    session.execute(update(Worker).where(Worker.pid == pid)
                    .values(beat_at=utcnow() - timedelta(seconds=seconds)))
    session.commit()


def process(name, pid, queue="q", host="h"):
    return worker_registry.Process(name=name, host=host, pid=pid, queue=queue,
                                   started_at=utcnow())


def test_a_killed_worker_drops_out_of_the_list_after_ten_missed_beats():
    # found by probing (2026-12-20): at the job stale limit (60 s) the dashboard said
    # "1 ready" for a minute after the worker was killed
    assert worker_registry.stale_after(60) == 10 * worker_registry.BEAT_INTERVAL_S
    assert worker_registry.stale_after(3) == 3


def test_a_beating_worker_is_live_until_its_beat_goes_stale(session):
    w1 = process("w1", 10)
    worker_registry.beat(session, w1, "starting")
    [row] = worker_registry.live(session, stale_s=60)
    assert (row["name"], row["state"], row["pid"], row["job_id"]) == ("w1", "starting", 10, None)
    worker_registry.beat(session, w1, "ready")
    [row] = worker_registry.live(session, stale_s=60)
    assert row["state"] == "ready" and row["started_at"] == w1.started_at
    age(session, 10, 120)
    assert worker_registry.live(session, stale_s=60) == []
    assert worker_registry.prune(session, older_than_s=60) == 1
    assert session.query(Worker).count() == 0
    # a worker that was paused past the limit comes back with its own start time, so the
    # list stays oldest first (found by probing, 2026-12-20: it restarted the clock)
    worker_registry.beat(session, w1, "ready")
    assert worker_registry.live(session, stale_s=60)[0]["started_at"] == w1.started_at


def test_a_name_is_one_live_process_and_each_process_removes_only_its_own_row(session):
    old, new = process("w", 1), process("w", 2)
    worker_registry.beat(session, old, "ready")
    assert worker_registry.name_taken(session, new, stale_s=60).pid == 1
    assert worker_registry.name_taken(session, old, stale_s=60) is None      # itself
    assert worker_registry.name_taken(session, process("other", 3), stale_s=60) is None
    age(session, 1, 120)                           # killed: the name is free once it is stale
    assert worker_registry.name_taken(session, new, stale_s=60) is None
    worker_registry.beat(session, new, "starting")
    assert [w["pid"] for w in worker_registry.live(session, stale_s=60)] == [2]
    worker_registry.remove(session, old)
    assert session.query(Worker).count() == 1
    worker_registry.remove(session, new)
    assert worker_registry.live(session, stale_s=60) == []


def test_a_name_whose_process_on_this_host_has_exited_is_free_at_once(session):
    """Found by probing (2026-12-25): a worker killed with -9 and restarted under its name a
    second later was refused for 10 s, "in use by a live worker"."""
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    worker_registry.beat(session, process("w", gone.pid, host="here"), "ready")
    assert worker_registry.name_taken(session, process("w", 2, host="here"), stale_s=60) is None
    # another host's process cannot be looked at: its fresh row holds the name
    assert worker_registry.name_taken(session, process("w", 2, host="there"), stale_s=60).pid == gone.pid
    zombie = subprocess.Popen([sys.executable, "-c", "pass"])   # exited, not yet reaped
    worker_registry.beat(session, process("z", zombie.pid, host="here"), "ready")
    time.sleep(0.5)
    assert worker_registry.name_taken(session, process("z", 3, host="here"), stale_s=60) is None
    zombie.wait()


def test_live_workers_show_the_job_they_run_and_only_their_queue(session):
    for name, pid, queue in (("a", 1, "q"), ("b", 2, "q"), ("c", 3, "other")):
        worker_registry.beat(session, process(name, pid, queue), "ready")
    job_id = jobs.create(session, "dp", {}, "h").id
    assert jobs.claim(session, job_id, "b", "v1", stale_s=60)
    found = {w["name"]: w["job_id"] for w in worker_registry.live(session, 60, queue="q")}
    assert found == {"a": None, "b": job_id}
    # a job whose heartbeat stopped is no one's, though it bears the name of the worker that
    # died with it and that a restarted process may reuse (found by probing, 2026-12-20)
    session.execute(update(Job).where(Job.id == job_id)
                    .values(heartbeat_at=utcnow() - timedelta(seconds=120)))
    session.commit()
    assert all(w["job_id"] is None for w in worker_registry.live(session, 60))


@pytest.fixture(scope="module")
def bare_service(tmp_path_factory):
    service = start_service(tmp_path_factory.mktemp("strider-registry"), workers=0, env={
        "STRIDER_HEARTBEAT_STALE_S": "3", "STRIDER_REENQUEUE_AFTER_S": "2"})
    yield service
    service.stop()


def wait_for_workers(http, predicate, timeout=300):    # a busy CI machine loads kernels slowly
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
        assert health["status"] == "ok" and health["workers"] == {"ready": 0, "starting": 0, "busy": 0}
        assert f"no worker is ready on queue '{bare_service.queue}'" in health["warning"]

        proc = bare_service.start_worker()
        [worker] = wait_for_workers(http, lambda ws: [w["state"] for w in ws] == ["ready"])
        assert worker["pid"] == proc.pid and worker["queue"] == bare_service.queue
        health = http.get("/v1/health").json()
        assert health["workers"] == {"ready": 1, "starting": 0, "busy": 0} and "warning" not in health

        job_id = http.post("/v1/jobs", json=MEDIUM_SOLVE).json()["id"]
        [worker] = wait_for_workers(http, lambda ws: ws and ws[0]["job_id"] == job_id)
        assert http.get(f"/v1/jobs/{job_id}").json()["worker"] == worker["name"]
        assert http.get("/v1/health").json()["workers"] == {"ready": 1, "starting": 0, "busy": 1}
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
        wait_for_workers(http, lambda ws: ws == [], timeout=60)   # the stale limit here is 3 s
        job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        assert "no worker is ready" in http.get("/v1/health").json()["warning"]
        assert http.get(f"/v1/jobs/{job_id}").json()["status"] == "queued"
        bare_service.start_worker()               # the queued job runs once one starts
        assert wait_status(http, job_id, {"succeeded", "failed"})["status"] == "succeeded"
    bare_service.stop_workers()


def own_worker(service, tmp_path, name, **env):
    """A worker process under ``name`` with extra settings; its output goes to a file."""
    log = tmp_path / f"{name}-{len(list(tmp_path.glob('*.log')))}.log"
    proc = subprocess.Popen([sys.executable, "-m", "workers"], cwd=ROOT,
                            env={**service.env, "STRIDER_WORKER_NAME": name, **env},
                            stdout=open(log, "wb"), stderr=subprocess.STDOUT,
                            preexec_fn=die_with_parent)
    return proc, log


def test_a_second_live_worker_under_one_name_is_refused(bare_service, tmp_path):
    with bare_service.client() as http:
        first, _ = own_worker(bare_service, tmp_path, "fixed")
        try:
            wait_for_workers(http, lambda ws: [w["pid"] for w in ws] == [first.pid])
            # the second one counts a worker as gone after 10 s without a beat, not 3 s: the
            # first one's beats may slip while it loads its kernels on a busy machine
            second, log = own_worker(bare_service, tmp_path, "fixed", STRIDER_HEARTBEAT_STALE_S="30")
            assert second.wait(timeout=60) == 2
            assert "the worker name 'fixed' is in use by a live worker" in log.read_text()
            wait_for_workers(http, lambda ws: [w["pid"] for w in ws] == [first.pid])
        finally:
            first.terminate()
            first.wait(timeout=30)


def test_a_worker_stopped_while_it_starts_leaves_the_registry(bare_service, tmp_path):
    """Found by probing (2026-12-20): SIGTERM before Celery's handlers were installed killed
    the process with its row left "starting" until the stale limit."""
    with bare_service.client() as http:
        # an empty kernel cache: the worker compiles its kernels for minutes, "starting"
        proc, _ = own_worker(bare_service, tmp_path, "slow", STRIDER_KERNEL_CACHE=str(tmp_path / "cold"))
        wait_for_workers(http, lambda ws: [(w["pid"], w["state"]) for w in ws] == [(proc.pid, "starting")])
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) != 0
        assert http.get("/v1/workers").json() == {"workers": []}     # at once, not when stale


def test_an_unreadable_registry_is_said_and_the_resend_loop_goes_on(tmp_path):
    """Found by probing (2026-12-20): on a database not migrated to the registry /v1/workers
    answered a bare 500, health put the SQL in "workers", and the failing prune stopped the
    resend loop from re-sending queued jobs."""
    from alembic import command

    from api.requeue import resend_due
    from api.routes.workers import RegistryUnreadable, live_workers
    from storage.db import session_for
    from storage.migrate import alembic_config
    from storage.settings import Settings

    settings = Settings(data_dir=tmp_path, reenqueue_after_s=0)
    settings.ensure_dirs()
    command.upgrade(alembic_config(settings.database_url), "0002")
    with pytest.raises(RegistryUnreadable, match="the worker registry cannot be read .*migrated"):
        live_workers(settings)
    with session_for(settings.database_url) as session:
        jobs.create(session, "dp", {}, "h")
    assert resend_due(settings) == 1


def test_celerys_own_command_refuses_a_pool_of_several_processes(bare_service, tmp_path):
    """Found by probing (2026-12-25): with Celery's default prefork pool every child that
    ran a job died ("fork() called from a process already using GNU OpenMP"), and each job
    failed after its retries with "its worker was lost"."""
    for pool in ([], ["--pool=prefork", "--concurrency=2"], ["--pool=threads"]):
        proc = subprocess.run([str(Path(sys.executable).with_name("celery")), "-A",
                               "workers.celery_app", "worker", *pool,
                               f"--queues={bare_service.queue}"],
                              cwd=ROOT, env=bare_service.env, capture_output=True, text=True,
                              timeout=120)
        assert proc.returncode == 2, (pool, proc.stdout[-2000:], proc.stderr[-2000:])
        assert "start Celery with --pool=solo" in proc.stdout + proc.stderr, pool
    with bare_service.client() as http:
        assert http.get("/v1/workers").json()["workers"] == []


def test_a_worker_started_by_celerys_own_command_registers_too(bare_service, tmp_path):
    """A worker started as `celery -A workers.celery_app worker` never registered, so health
    said no worker was ready while it ran jobs."""
    log = tmp_path / "celery.log"
    proc = subprocess.Popen([str(Path(sys.executable).with_name("celery")), "-A", "workers.celery_app",
                             "worker", "--pool=solo", f"--queues={bare_service.queue}",
                             "--without-gossip", "--without-mingle", "--without-heartbeat"],
                            cwd=ROOT, env=bare_service.env, stdout=open(log, "wb"),
                            stderr=subprocess.STDOUT, preexec_fn=die_with_parent)
    try:
        with bare_service.client() as http:
            [worker] = wait_for_workers(http, lambda ws: [(w["pid"], w["state"]) for w in ws]
                                        == [(proc.pid, "ready")])
            job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
            job = wait_status(http, job_id, {"succeeded", "failed"})
            assert job["status"] == "succeeded" and job["worker"] == worker["name"]
            proc.terminate()
            proc.wait(timeout=60)
            wait_for_workers(http, lambda ws: ws == [], timeout=5)   # removed as it exited
    finally:
        if proc.poll() is None:
            proc.kill()
