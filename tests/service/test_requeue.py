"""A job is never lost: one stored as queued while nothing consumes it is sent again when the
API starts and run when a worker comes up."""

import time

from storage import jobs
from storage.db import session_for
from storage.migrate import upgrade
from tests.conftest import LINEAR_MIN_TIME, start_service, wait_status


def test_queued_job_in_sql_is_picked_up_by_a_late_worker(tmp_path):
    data = tmp_path / "requeue"
    data.mkdir()
    db_url = f"sqlite:///{data.resolve() / 'strider.sqlite'}"
    upgrade(db_url)
    with session_for(db_url) as session:  # stored, never sent to any broker
        orphan = jobs.create(session, "dp", LINEAR_MIN_TIME, "f" * 64).id

    service = start_service(data, workers=0)
    try:
        with service.client() as http:
            time.sleep(2)
            assert http.get(f"/v1/jobs/{orphan}").json()["status"] == "queued"
            service.start_worker()
            job = wait_status(http, orphan, {"succeeded", "failed"})
            assert job["status"] == "succeeded", job["error"]
            assert job["attempts"] == 1
    finally:
        service.stop()


def test_job_submitted_while_the_broker_is_down_runs_once_it_is_back(tmp_path):
    data = tmp_path / "brokerless"
    dead_broker = {"STRIDER_BROKER_URL": "redis://127.0.0.1:9/0"}  # nothing listens on port 9
    service = start_service(data, dead_broker, workers=0, healthy=False)
    try:
        with service.client() as http:
            health = http.get("/v1/health")
            assert health.status_code == 503
            assert health.json()["database"] == "ok" and health.json()["broker"].startswith("error")
            response = http.post("/v1/jobs", json=LINEAR_MIN_TIME)
            assert response.status_code == 202
            job_id = response.json()["id"]
            job = http.get(f"/v1/jobs/{job_id}").json()
            assert job["status"] == "queued"
    finally:
        service.stop()

    service = start_service(data, workers=1)  # same database, the embedded broker reachable
    try:
        with service.client() as http:
            job = wait_status(http, job_id, {"succeeded", "failed"})
            assert job["status"] == "succeeded", job["error"]
    finally:
        service.stop()


def test_duplicate_deliveries_run_a_job_once(tmp_path):
    from storage.queue import enqueue

    service = start_service(tmp_path / "dupes", workers=2)
    try:
        with session_for(service.database_url) as session:
            job_id = jobs.create(session, "dp", LINEAR_MIN_TIME, "d" * 64).id
            for _ in range(4):  # two workers race for the same id
                enqueue(service.broker_url, service.queue, job_id)
            jobs.mark_enqueued(session, job_id)        # as a submission records its send
        with service.client() as http:
            wait_status(http, job_id, {"succeeded", "failed"})
            deadline = time.monotonic() + 60  # the losing deliveries are consumed and skipped
            while service.log_path.read_text().count("not claimable") < 3:
                assert time.monotonic() < deadline, service.log()
                time.sleep(0.3)
            job = http.get(f"/v1/jobs/{job_id}").json()
        assert job["status"] == "succeeded" and job["attempts"] == 1
        assert service.log_path.read_text().count("not claimable") == 3
    finally:
        service.stop()


def test_the_embedded_broker_drops_what_it_delivered(tmp_path):
    # found by probing (2026-12-19): kombu's SQLAlchemy transport keeps every delivered
    # message, so broker.sqlite grew with every job and every resend
    import sqlite3

    service = start_service(tmp_path / "pruned", env={"STRIDER_REENQUEUE_AFTER_S": "2"})
    try:
        with service.client() as http:
            for _ in range(3):
                job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
                assert wait_status(http, job_id, {"succeeded", "failed"})["status"] == "succeeded"
        broker = sqlite3.connect(service.data_dir / "broker.sqlite", timeout=30)
        deadline = time.monotonic() + 30
        while broker.execute("SELECT count(*) FROM kombu_message").fetchone()[0] > 0:
            assert time.monotonic() < deadline, "delivered messages are still kept"
            time.sleep(0.5)
        broker.close()
    finally:
        service.stop()


def test_a_job_submitted_during_a_round_sends_no_other_job_twice(session, tmp_path):
    """Found by CI (2026-12-20): a round that ran between a submission's row and its message
    counted the new job among those the broker should hold, found one message too few, and
    sent an older job a second time."""
    import sqlite3
    from datetime import timedelta

    from sqlalchemy import update

    from api.requeue import lost_messages
    from storage.models import Job, utcnow
    from storage.queue import enqueue
    from storage.settings import Settings

    settings = Settings(data_dir=tmp_path / "data")
    settings.ensure_dirs()
    sent = [jobs.create(session, "dp", {}, "h").id for _ in range(3)]
    for job_id in sent:
        enqueue(settings.broker_url, settings.queue, job_id)
        jobs.mark_enqueued(session, job_id)
    session.execute(update(Job).where(Job.id.in_(sent))
                    .values(enqueued_at=utcnow() - timedelta(seconds=100)))
    session.commit()
    jobs.create(session, "dp", {}, "h")                 # stored; its message is not sent yet
    assert lost_messages(settings, session, 30) == []
    broker = sqlite3.connect(settings.data_dir / "broker.sqlite", timeout=30)
    with broker:                                        # the broker loses one message
        broker.execute("DELETE FROM kombu_message WHERE id = (SELECT min(id) FROM kombu_message)")
    broker.close()
    assert lost_messages(settings, session, 30) == sent[:1]


def test_jobs_waiting_for_a_worker_pile_up_no_duplicates_and_lost_ones_are_sent_again(tmp_path):
    """Found by probing (2026-12-20): each queued job was sent again every 30 s while no
    worker took it, so 500 jobs behind a long one put ~1,000 duplicate messages a minute into
    the broker, which a worker then had to skip one by one. Now only what the broker lacks is
    sent again."""
    import sqlite3

    # rounds every second; a submission's send is given 2 s before it counts as failed
    service = start_service(tmp_path / "waiting", workers=0, env={"STRIDER_REENQUEUE_AFTER_S": "2"})
    try:
        broker = sqlite3.connect(service.data_dir / "broker.sqlite", timeout=30)
        waiting = lambda: broker.execute(  # noqa: E731
            "SELECT count(*) FROM kombu_message WHERE visible = 1").fetchone()[0]
        with service.client() as http:
            ids = [http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"] for _ in range(4)]
            time.sleep(6)                                # six resend rounds
            assert waiting() == 4
            with broker:                                 # the broker loses two messages
                broker.execute("DELETE FROM kombu_message WHERE id IN "
                               "(SELECT id FROM kombu_message WHERE visible = 1 LIMIT 2)")
            deadline = time.monotonic() + 30
            while waiting() < 4:
                assert time.monotonic() < deadline, "lost messages were not sent again"
                time.sleep(0.2)
            time.sleep(3)                                # three more rounds
            assert waiting() == 4
            service.start_worker()
            for job_id in ids:
                assert wait_status(http, job_id, {"succeeded", "failed"})["status"] == "succeeded"
        broker.close()
    finally:
        service.stop()


def _declare(url):
    from storage.queue import declare_queue
    return declare_queue(url, "strider")


def test_workers_started_together_on_a_fresh_broker_all_declare_its_queue(tmp_path):
    """Found by a test run (2026-12-20): two workers started at once on a new SQLite broker
    both inserted the queue's row, and the one that lost the race on the unique name stopped
    ("Unrecoverable error: IntegrityError"). Four processes declare at once, ten times over."""
    import multiprocessing
    import sqlite3

    for trial in range(10):
        broker = tmp_path / f"broker-{trial}.sqlite"
        with multiprocessing.get_context("fork").Pool(4) as pool:
            assert pool.map(_declare, [f"sqla+sqlite:///{broker}"] * 4) == [True] * 4
        with sqlite3.connect(broker) as db:
            assert db.execute("SELECT name FROM kombu_queue").fetchall() == [("strider",)]


def test_a_failure_repeated_every_round_is_logged_once_until_it_changes(caplog):
    """Found by probing (2026-12-25): on an unmigrated database the resend loop wrote a
    traceback every 5 s."""
    import logging

    from api.requeue import Failing

    failing = Failing("periodic re-enqueue")
    with caplog.at_level(logging.INFO, logger="api.requeue"):
        for _ in range(5):
            failing.report(RuntimeError('relation "jobs" does not exist'))
        failing.report(RuntimeError("connection refused"))
        failing.ok()
        failing.ok()
    lines = [r.getMessage() for r in caplog.records]
    assert lines == ["periodic re-enqueue failed (logged again when the error changes)"] * 2 + \
        ["periodic re-enqueue works again"]
