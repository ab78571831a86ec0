"""The job state machine in SQL (storage/jobs.py) on both databases, without a service."""

from datetime import timedelta

import numpy as np
import pytest
from sqlalchemy import update

from storage import artifacts, jobs
from storage.models import Job, utcnow


def age_heartbeat(session, job_id, seconds):
    session.execute(update(Job).where(Job.id == job_id)
                    .values(heartbeat_at=utcnow() - timedelta(seconds=seconds)))
    session.commit()


def test_one_claim_wins_and_a_stale_job_can_be_taken_over(session):
    job_id = jobs.create(session, "dp", {}, "h").id
    assert jobs.claim(session, job_id, "a", "v1", stale_s=60)
    assert not jobs.claim(session, job_id, "b", "v1", stale_s=60)  # a is alive
    jobs.heartbeat(session, job_id, "a", {"iteration": 1661})
    age_heartbeat(session, job_id, 120)
    assert jobs.claim(session, job_id, "b", "v1", stale_s=60)
    # the retry starts with no progress: the dead attempt's would run backwards (found by
    # probing, 2026-12-25)
    job = jobs.get(session, job_id)
    session.refresh(job)
    assert job.progress is None
    assert not jobs.finish(session, job_id, "a", "succeeded")  # a lost the job
    assert jobs.finish(session, job_id, "b", "succeeded", result={"x": 1})
    job = jobs.get(session, job_id)
    session.refresh(job)
    assert (job.status, job.worker, job.attempts, job.result) == ("succeeded", "b", 2, {"x": 1})
    assert not jobs.claim(session, job_id, "c", "v1", stale_s=0)  # terminal stays terminal


def test_artifacts_are_registered_with_the_terminal_status_and_only_by_the_owner(session, tmp_path):
    # found by probing the service (2026-12-19): a running job listed and served the artifacts
    # it had registered so far, one commit each, before its status was final
    entry = artifacts.write_array(tmp_path, "j/x.zarr", np.arange(6.0).reshape(2, 3), [], {})
    job_id = jobs.create(session, "ddp", {}, "h").id
    assert jobs.claim(session, job_id, "a", "v1", stale_s=60)
    age_heartbeat(session, job_id, 120)
    assert jobs.claim(session, job_id, "b", "v1", stale_s=60)
    assert not jobs.finish(session, job_id, "a", "succeeded", artifacts={"x": entry})
    assert jobs.get(session, job_id).artifacts == []    # the worker that lost the job adds none
    assert jobs.finish(session, job_id, "b", "succeeded", artifacts={"x": entry, "y": entry})
    job = jobs.get(session, job_id)
    session.refresh(job)
    assert job.status == "succeeded" and sorted(a.name for a in job.artifacts) == ["x", "y"]


def test_cancel_queued_is_final_and_running_is_flagged(session):
    queued = jobs.create(session, "dp", {}, "h").id
    assert jobs.request_cancel(session, queued) == "cancelled"
    assert not jobs.claim(session, queued, "a", "v1", stale_s=60)

    running = jobs.create(session, "dp", {}, "h").id
    assert jobs.claim(session, running, "a", "v1", stale_s=60)
    assert jobs.request_cancel(session, running) == "running"
    assert jobs.heartbeat(session, running, "a", {"iteration": 3}) == (True, True)


def test_a_heartbeat_tells_a_worker_that_lost_its_job(session):
    # found by probing (2026-12-19): a worker paused past the stale limit ran on and rewrote
    # the files of the job another worker had finished meanwhile
    job_id = jobs.create(session, "pi2", {}, "h").id
    assert jobs.claim(session, job_id, "a", "v1", stale_s=60)
    assert jobs.heartbeat(session, job_id, "a", None) == (False, True)
    age_heartbeat(session, job_id, 120)
    assert jobs.claim(session, job_id, "b", "v1", stale_s=60)
    assert jobs.heartbeat(session, job_id, "a", {"update": 9}) == (False, False)
    assert jobs.get(session, job_id).progress != {"update": 9}     # a's beat changed nothing
    assert jobs.finish(session, job_id, "b", "succeeded")
    assert jobs.heartbeat(session, job_id, "b", None) == (False, False)


def test_due_for_enqueue_finds_what_the_broker_may_have_lost(session):
    never_sent = jobs.create(session, "dp", {}, "h").id
    just_sent = jobs.create(session, "dp", {}, "h").id
    jobs.mark_enqueued(session, just_sent)
    abandoned = jobs.create(session, "dp", {}, "h").id
    jobs.claim(session, abandoned, "a", "v1", stale_s=60)
    alive = jobs.create(session, "dp", {}, "h").id
    jobs.claim(session, alive, "b", "v1", stale_s=60)
    age_heartbeat(session, abandoned, 120)
    assert jobs.queued_unsent(session, older_than_s=30) == []     # its submission is sending it
    assert jobs.queued_unsent(session, older_than_s=0) == [never_sent]
    assert jobs.queued_sent(session, older_than_s=30) == []
    assert jobs.abandoned_running(session, older_than_s=30, stale_s=60) == [abandoned]
    # only a confirmed send counts as a message on the queue
    assert jobs.waiting_sent_by(session, utcnow()) == 1
    assert jobs.waiting_sent_by(session, utcnow() - timedelta(seconds=10)) == 0
    session.execute(update(Job).where(Job.id.in_([just_sent, never_sent]))
                    .values(created_at=utcnow() - timedelta(seconds=100)))
    session.execute(update(Job).where(Job.id == just_sent)
                    .values(enqueued_at=utcnow() - timedelta(seconds=100)))
    session.commit()
    assert jobs.queued_unsent(session, older_than_s=30) == [never_sent]
    assert jobs.queued_sent(session, older_than_s=30) == [just_sent]
    jobs.request_cancel(session, never_sent)        # a cancelled one is sent no more
    assert jobs.queued_unsent(session, older_than_s=0) == []
    assert jobs.waiting_sent_by(session, utcnow()) == 1


def test_release_puts_a_job_back_and_cancel_abandoned_closes_it(session):
    job_id = jobs.create(session, "dp", {}, "h").id
    jobs.claim(session, job_id, "a", "v1", stale_s=60)
    assert not jobs.release(session, job_id, "b")
    assert jobs.release(session, job_id, "a")
    assert jobs.get(session, job_id).status == "queued"
    jobs.claim(session, job_id, "a", "v1", stale_s=60)
    jobs.request_cancel(session, job_id)
    age_heartbeat(session, job_id, 120)
    assert jobs.cancel_abandoned(session, stale_s=60) == [job_id]
    job = jobs.get(session, job_id)
    session.refresh(job)
    assert job.status == "cancelled"


def test_a_job_handed_back_after_a_cancel_request_is_cancelled(session):
    # found by probing (2026-12-19): cancel, then the worker's SIGTERM within its 0.5 s beat,
    # left the job queued with cancel_requested, which no claim takes: queued for ever
    job_id = jobs.create(session, "pi2", {}, "h").id
    jobs.claim(session, job_id, "a", "v1", stale_s=60)
    assert jobs.request_cancel(session, job_id) == "running"
    assert jobs.release(session, job_id, "a")
    job = jobs.get(session, job_id)
    session.refresh(job)
    assert (job.status, job.error) == ("cancelled", "cancelled (worker shut down)")
    # one stored in that state before the fix is closed by the requeue loop's sweep
    stuck = jobs.create(session, "pi2", {}, "h").id
    session.execute(update(Job).where(Job.id == stuck).values(cancel_requested=True))
    session.commit()
    assert jobs.cancel_abandoned(session, stale_s=60) == [stuck]
    assert jobs.get(session, stuck).status == "cancelled"


def test_a_job_is_retried_after_lost_workers_up_to_the_limit_then_failed(session):
    job_id = jobs.create(session, "pi2", {}, "h").id
    assert jobs.claim(session, job_id, "a", "v1", stale_s=60, max_retries=1)
    assert jobs.release(session, job_id, "a")              # a graceful hand-back is no retry
    assert jobs.claim(session, job_id, "a", "v1", stale_s=60, max_retries=1)
    age_heartbeat(session, job_id, 120)                    # a is lost
    assert jobs.fail_exhausted(session, stale_s=60, max_retries=1) == []
    assert jobs.claim(session, job_id, "b", "v1", stale_s=60, max_retries=1)
    job = jobs.get(session, job_id)
    session.refresh(job)
    assert (job.attempts, job.retries) == (3, 1)
    age_heartbeat(session, job_id, 120)                    # b is lost too
    assert not jobs.claim(session, job_id, "c", "v1", stale_s=60, max_retries=1)
    assert jobs.fail_exhausted(session, stale_s=60, max_retries=1) == [job_id]
    session.refresh(job)
    assert job.status == "failed" and "STRIDER_MAX_RETRIES=1" in job.error, job.error
    assert not jobs.claim(session, job_id, "d", "v1", stale_s=0)


def _succeeded(session):
    job_id = jobs.create(session, "pi2", {}, "h").id
    assert jobs.claim(session, job_id, "a", "v1", stale_s=60)
    assert jobs.finish(session, job_id, "a", "succeeded", result={})
    return job_id


def test_a_job_and_a_reader_of_it_are_never_both_kept_and_deleted(session):
    """Found by probing (2026-12-25): a delete and a submission that reads the deleted job,
    sent together, both succeeded in 14 of 15 tries, and the reader failed in its worker.
    Now the delete finds the reader, or the submission finds its source gone."""
    import threading

    from storage.db import session_for

    source = _succeeded(session)
    reader = jobs.create(session, "pi2", {"continue_from": source}, "h", reads=[source])
    assert not jobs.delete(session, source)                 # read by a queued job
    jobs.request_cancel(session, reader.id)
    jobs.cancel_abandoned(session, 60)
    assert jobs.delete(session, source)                     # its reader finished
    with pytest.raises(jobs.SourceGone, match=f"job {source}, which this job reads, was deleted"):
        jobs.create(session, "pi2", {"continue_from": source}, "h", reads=[source])
    assert jobs.readers(session, source) == []              # nothing was stored

    url = session.bind.url.render_as_string(hide_password=False)
    for _ in range(12):                                     # both at once
        source = _succeeded(session)
        outcome, start = {}, threading.Barrier(2)

        def submit():
            with session_for(url) as own:
                start.wait()
                try:
                    outcome["reader"] = jobs.create(own, "pi2", {"continue_from": source}, "h",
                                                    reads=[source]).id
                except jobs.SourceGone:
                    outcome["reader"] = None

        def remove():
            with session_for(url) as own:
                start.wait()
                outcome["deleted"] = jobs.delete(own, source)

        threads = [threading.Thread(target=f) for f in (submit, remove)]
        [t.start() for t in threads]
        [t.join(timeout=60) for t in threads]
        assert outcome["deleted"] != (outcome["reader"] is not None), outcome
        if outcome["reader"] is not None:                   # clear it for the next round
            jobs.request_cancel(session, outcome["reader"])
            jobs.cancel_abandoned(session, 60)
