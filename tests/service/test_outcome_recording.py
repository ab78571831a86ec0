"""A worker records a job's outcome through a database outage (workers/tasks.py, _record)."""

import pytest
from sqlalchemy.exc import OperationalError

from storage import jobs
from storage.db import session_for
from storage.migrate import upgrade
from storage.settings import Settings
from workers import tasks


@pytest.fixture
def running_job(tmp_path):
    settings = Settings(data_dir=tmp_path)
    settings.ensure_dirs()
    upgrade(settings.database_url)
    with session_for(settings.database_url) as session:
        job_id = jobs.create(session, "dp", {}, "h").id
        assert jobs.claim(session, job_id, "w", "v1", stale_s=60)
    return settings, job_id


def _down_for(calls: int, monkeypatch):
    """jobs.finish as the database answers while it is down for its first ``calls`` calls:
    the driver's error for a refused connection (found by probing, 2026-12-25: a 25 s outage
    as a job ended threw its result away and counted a lost worker)."""
    real, seen = jobs.finish, []

    def finish(*args, **kwargs):
        seen.append(1)
        if len(seen) <= calls:
            raise OperationalError("SELECT 1", {}, Exception("connection refused"))
        return real(*args, **kwargs)
    monkeypatch.setattr(tasks.jobs, "finish", finish)
    monkeypatch.setattr(tasks.time, "sleep", lambda s: None)
    return seen


def test_an_outcome_is_recorded_once_the_database_answers_again(running_job, monkeypatch):
    settings, job_id = running_job
    seen = _down_for(3, monkeypatch)
    assert tasks._record(settings, job_id, "w", "succeeded", result={"iterations": 7})
    assert len(seen) == 4
    with session_for(settings.database_url) as session:
        job = jobs.get(session, job_id)
        assert (job.status, job.result) == ("succeeded", {"iterations": 7})


def test_an_outage_longer_than_the_patience_leaves_the_job_running(running_job, monkeypatch):
    settings, job_id = running_job
    _down_for(10**6, monkeypatch)
    clock = iter(range(0, 10**6, 10))
    monkeypatch.setattr(tasks.time, "monotonic", lambda: float(next(clock)))
    with pytest.raises(OperationalError):
        tasks._record(settings, job_id, "w", "succeeded")
    with session_for(settings.database_url) as session:
        assert jobs.get(session, job_id).status == "running"   # for another worker to resume


def test_a_worker_whose_warm_up_fails_or_is_told_to_stop_does_not_go_on(monkeypatch):
    """Found by probing (2026-12-25): Celery logs and forgets an exception of its worker_init
    receivers, and a SIGTERM raised inside Numba's compiler callbacks was swallowed once, so
    the worker went on to take jobs."""
    import core.warm_up
    from workers import celery_app
    from workers.monitor import SHUTTING_DOWN

    def broken():
        raise RuntimeError("no compiled object yet")
    monkeypatch.setattr(core.warm_up, "warm_up", broken)
    with pytest.raises(SystemExit) as stopped:
        celery_app._warm_up()
    assert stopped.value.code == 1
    monkeypatch.setattr(core.warm_up, "warm_up", lambda: SHUTTING_DOWN.set())
    try:
        with pytest.raises(SystemExit) as stopped:
            celery_app._warm_up()
        assert stopped.value.code == 143
    finally:
        SHUTTING_DOWN.clear()
