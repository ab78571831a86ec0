"""Reading and changing job records: the state machine queued -> running -> terminal.

Every transition is one conditional UPDATE, so concurrent workers, duplicate broker
deliveries and a cancel racing a claim cannot both win.
"""

from __future__ import annotations

from datetime import datetime, timedelta, timezone
from typing import Any

from sqlalchemy import String, case, cast, exists, func, or_, select, update
from sqlalchemy import delete as sa_delete
from sqlalchemy.orm import Session, aliased, defer, selectinload

from storage.models import TERMINAL_STATUSES, Artifact, Job, utcnow


class SourceGone(Exception):
    """A job that a new job reads was deleted while the new one was submitted."""

    def __init__(self, source: str):
        super().__init__(f"job {source}, which this job reads, was deleted while it was submitted")
        self.source = source


def create(session: Session, kind: str, spec: dict, spec_hash: str, reads=()) -> Job:
    """Store a queued job. ``reads``: the jobs it reads, which must still have succeeded when
    it is stored (``SourceGone`` otherwise, and nothing is stored): each is locked for the
    check (on Postgres), so that a delete of it either waits and then finds this reader, or
    has removed it before the check."""
    job = Job(kind=kind, spec=spec, spec_hash=spec_hash, status="queued", created_at=utcnow())
    session.add(job)
    session.flush()
    for source in reads:
        held = select(Job.id).where(Job.id == source, Job.status == "succeeded")
        if session.execute(held.with_for_update(read=True)).first() is None:
            session.rollback()
            raise SourceGone(source)
    session.commit()
    return job


def get(session: Session, job_id: str) -> Job | None:
    """The job with its artifacts, or None. An id holding NUL names no job: Postgres text has
    no NUL, and looking one up fails instead of finding nothing."""
    if "\x00" in job_id:
        return None
    return session.scalar(select(Job).where(Job.id == job_id).options(selectinload(Job.artifacts)))


def list_jobs(session: Session, status: str | None = None, kind: str | None = None,
              limit: int = 100, before: tuple[datetime, str] | None = None,
              full: bool = True) -> list[Job]:
    """Newest first; ``before``: (created_at, id) of a job, only jobs listed after it (the
    next page; that job need not exist any more); ``full``: with results and artifacts (a
    summary list reads neither)."""
    query = select(Job).order_by(Job.created_at.desc(), Job.id.desc())
    query = query.options(selectinload(Job.artifacts)) if full else query.options(defer(Job.result))
    if status:
        query = query.where(Job.status == status)
    if kind:
        query = query.where(Job.kind == kind)
    if before is not None:
        created, job_id = before
        query = query.where(or_(Job.created_at < created,
                                (Job.created_at == created) & (Job.id < job_id)))
    return list(session.scalars(query.limit(limit)))


def count(session: Session) -> int:
    return session.scalar(select(func.count()).select_from(Job))


def mark_enqueued(session: Session, job_id: str) -> None:
    session.execute(update(Job).where(Job.id == job_id).values(enqueued_at=utcnow()))
    session.commit()


def queued_unsent(session: Session, older_than_s: float) -> list[str]:
    """Queued jobs (no cancel asked) no send of which was confirmed, created (or handed back)
    over ``older_than_s`` ago: the submission's send failed, or the API stopped before it
    recorded one. Younger ones are still being sent."""
    query = (select(Job.id)
             .where(Job.status == "queued", Job.cancel_requested.is_(False),
                    Job.enqueued_at.is_(None), Job.created_at <= _ago(older_than_s))
             .order_by(Job.created_at))
    return list(session.scalars(query))


def queued_sent(session: Session, older_than_s: float) -> list[str]:
    """Queued jobs (no cancel asked) last sent over ``older_than_s`` ago, the longest unsent
    first: those whose message the broker may have lost."""
    query = (select(Job.id)
             .where(Job.status == "queued", Job.cancel_requested.is_(False),
                    Job.enqueued_at <= _ago(older_than_s))
             .order_by(Job.enqueued_at, Job.created_at))
    return list(session.scalars(query))


def _ago(seconds: float) -> datetime:
    return utcnow() - timedelta(seconds=seconds)


def abandoned_running(session: Session, older_than_s: float, stale_s: float) -> list[str]:
    """Running jobs whose worker stopped beating, not sent for ``older_than_s``: another
    worker may take them over."""
    now = utcnow()
    query = select(Job.id).where(
        Job.status == "running", Job.heartbeat_at < now - timedelta(seconds=stale_s),
        or_(Job.enqueued_at.is_(None), Job.enqueued_at < now - timedelta(seconds=older_than_s)))
    return list(session.scalars(query))


def waiting_sent_by(session: Session, moment: datetime) -> int:
    """How many queued jobs wait for a worker with a send confirmed by ``moment``: each has
    its message on the queue then, unless the broker lost it. (A queued job flagged for
    cancel runs never.)"""
    return session.scalar(select(func.count()).select_from(Job).where(
        Job.status == "queued", Job.cancel_requested.is_(False), Job.enqueued_at <= moment))


def claim(session: Session, job_id: str, worker: str, code_version: str, stale_s: float,
          max_retries: int | None = None) -> bool:
    """Atomically take a job: queued, or running with a heartbeat older than ``stale_s``
    (a retry; at most ``max_retries`` of them, None: no limit)."""
    now = utcnow()
    abandoned = (Job.status == "running") & (Job.heartbeat_at < now - timedelta(seconds=stale_s))
    if max_retries is not None:
        abandoned = abandoned & (Job.retries < max_retries)
    result = session.execute(
        update(Job)
        .where(Job.id == job_id, Job.cancel_requested.is_(False),
               or_(Job.status == "queued", abandoned))
        .values(status="running", worker=worker, code_version=code_version, heartbeat_at=now,
                progress=None,               # a retry's progress is its own, not the dead one's
                started_at=func.coalesce(Job.started_at, now), attempts=Job.attempts + 1,
                retries=Job.retries + case((Job.status == "running", 1), else_=0)))
    session.commit()
    return result.rowcount == 1


def heartbeat(session: Session, job_id: str, worker: str,
              progress: dict | None) -> tuple[bool, bool]:
    """Record progress and liveness while ``worker`` owns the running job; return (whether a
    cancel was requested, whether it still owns the job: a worker that was paused past the
    stale limit finds another one running it, or the job finished)."""
    values: dict[str, Any] = {"heartbeat_at": utcnow()}
    if progress is not None:
        values["progress"] = progress
    res = session.execute(update(Job).where(Job.id == job_id, Job.worker == worker,
                                            Job.status == "running").values(**values))
    session.commit()
    cancel = bool(session.scalar(select(Job.cancel_requested).where(Job.id == job_id)))
    return cancel, res.rowcount == 1


def finish(session: Session, job_id: str, worker: str, status: str, *, result: dict | None = None,
           error: str | None = None, progress: dict | None = None,
           artifacts: dict[str, dict] | None = None) -> bool:
    """Move a running job owned by ``worker`` to a terminal status, registering its
    ``artifacts`` (name → entry) in the same transaction: a job that is not finished lists
    none, and a finished one all of them."""
    assert status in TERMINAL_STATUSES
    values: dict[str, Any] = {"status": status, "finished_at": utcnow(), "heartbeat_at": utcnow(),
                              "result": result, "error": error}
    if progress is not None:
        values["progress"] = progress
    res = session.execute(update(Job).where(Job.id == job_id, Job.worker == worker,
                                            Job.status == "running").values(**values))
    if res.rowcount != 1:
        session.rollback()
        return False
    for name, entry in (artifacts or {}).items():
        _put_artifact(session, job_id, name, entry)
    session.commit()
    return True


def release(session: Session, job_id: str, worker: str) -> bool:
    """Hand a running job back to the queue (its worker is shutting down); its checkpoint stays.
    A job whose cancel was requested meanwhile is cancelled instead: no claim would take it."""
    now = utcnow()
    cancelled = session.execute(
        update(Job).where(Job.id == job_id, Job.worker == worker, Job.status == "running",
                          Job.cancel_requested.is_(True))
        .values(status="cancelled", finished_at=now, error="cancelled (worker shut down)"))
    res = session.execute(update(Job).where(Job.id == job_id, Job.worker == worker,
                                            Job.status == "running")
                          .values(status="queued", worker=None, enqueued_at=None))
    session.commit()
    return cancelled.rowcount + res.rowcount == 1


def _put_artifact(session: Session, job_id: str, name: str, entry: dict) -> None:
    """Register (or, for a job run again after its worker died, replace) an artifact."""
    old = session.scalar(select(Artifact).where(Artifact.job_id == job_id, Artifact.name == name))
    if old is not None:
        session.delete(old)
        session.flush()
    session.add(Artifact(job_id=job_id, name=name, created_at=utcnow(), **entry))


def request_cancel(session: Session, job_id: str) -> str | None:
    """Cancel a queued job at once, flag a running one for its worker; return the new status."""
    now = utcnow()
    session.execute(update(Job).where(Job.id == job_id, Job.status == "queued")
                    .values(status="cancelled", cancel_requested=True, finished_at=now,
                            error="cancelled before it started"))   # as a running one says why
    session.execute(update(Job).where(Job.id == job_id, Job.status == "running")
                    .values(cancel_requested=True))
    session.commit()
    return session.scalar(select(Job.status).where(Job.id == job_id))


def readers(session: Session, job_id: str) -> list[tuple[str, str]]:
    """Queued or running jobs whose spec names ``job_id`` (a recipe's source job, a pi2
    job's continue_from): (id, status) of each."""
    return list(session.execute(select(Job.id, Job.status).where(
        Job.status.in_(("queued", "running")), Job.id != job_id,
        cast(Job.spec, String).contains(job_id))).all())


def delete(session: Session, job_id: str) -> bool:
    """Remove a finished job and its artifact records (not its files); False if it is not
    finished (a queued or running one is cancelled first) or a queued or running job reads
    it. The row is locked first (on Postgres: a submit checking it as its source finishes
    first), and the readers are checked in the delete itself (on SQLite the statement is
    atomic), so a reader stored meanwhile keeps its source."""
    session.execute(select(Job.id).where(Job.id == job_id).with_for_update())
    reader = aliased(Job)
    unread = ~exists().where(reader.status.in_(("queued", "running")), reader.id != job_id,
                             cast(reader.spec, String).contains(job_id))
    res = session.execute(sa_delete(Job).where(Job.id == job_id,
                                               Job.status.in_(TERMINAL_STATUSES), unread))
    session.commit()
    return res.rowcount == 1


def as_utc(moment: datetime | None) -> datetime | None:
    """SQLite hands back naive datetimes; everything stored is UTC."""
    if moment is None or moment.tzinfo is not None:
        return moment
    return moment.replace(tzinfo=timezone.utc)


def cancel_abandoned(session: Session, stale_s: float) -> list[str]:
    """A running job whose worker died after a cancel request will never be claimed again
    (claims skip cancelled jobs), nor a queued one flagged for cancelling (a job handed back
    as the cancel arrived, stored before ``release`` cancelled such jobs); close them here.
    Returns their ids."""
    now = utcnow()
    abandoned = ((Job.status == "running") & Job.cancel_requested.is_(True)
                 & (Job.heartbeat_at < now - timedelta(seconds=stale_s))) \
        | ((Job.status == "queued") & Job.cancel_requested.is_(True))
    ids = list(session.scalars(select(Job.id).where(abandoned)))
    if ids:
        session.execute(update(Job).where(Job.id.in_(ids), abandoned)
                        .values(status="cancelled", finished_at=now, error="cancelled (worker gone)"))
    session.commit()
    return ids


def fail_exhausted(session: Session, stale_s: float, max_retries: int) -> list[str]:
    """Fail the running jobs whose worker stopped beating after ``max_retries`` retries:
    no claim takes them again (a job that kills every worker it runs on would take the
    workers down one after another). Returns their ids."""
    now = utcnow()
    exhausted = ((Job.status == "running") & Job.cancel_requested.is_(False)
                 & (Job.heartbeat_at < now - timedelta(seconds=stale_s))
                 & (Job.retries >= max_retries))
    found = list(session.execute(select(Job.id, Job.retries).where(exhausted)))
    for job_id, retries in found:
        session.execute(update(Job).where(Job.id == job_id, exhausted).values(
            status="failed", finished_at=now,
            error=(f"its worker was lost {retries + 1} time(s) (killed, out of memory, or cut "
                   f"off from the database); after {retries} retries it is not run again "
                   f"(STRIDER_MAX_RETRIES={max_retries})")))
    session.commit()
    return [job_id for job_id, _ in found]
