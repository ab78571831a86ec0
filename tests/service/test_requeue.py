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
            job = wait_status(http, orphan, {"succeeded", "failed"}, timeout=120)
            assert job["status"] == "succeeded", job["error"]
            assert job["attempts"] == 1
    finally:
        service.stop()
