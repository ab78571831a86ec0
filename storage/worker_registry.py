"""The worker registry: each worker process beats its row every few seconds, so the API can
tell whether any worker will take the jobs it queues."""

from __future__ import annotations

from datetime import timedelta

from sqlalchemy import delete, select, update
from sqlalchemy.orm import Session

from storage.jobs import as_utc
from storage.models import WORKER_STATES, Job, Worker, utcnow


def beat_interval(stale_s: float) -> float:
    """How often a worker beats: several beats fit in the stale limit, so one late beat
    does not make a live worker look gone."""
    return max(0.5, min(5.0, stale_s / 4))


def beat(session: Session, name: str, *, host: str, pid: int, queue: str, state: str) -> None:
    """Record that worker ``name`` is alive (insert its row, or refresh it)."""
    assert state in WORKER_STATES
    now = utcnow()
    res = session.execute(update(Worker).where(Worker.name == name, Worker.pid == pid)
                          .values(state=state, beat_at=now, host=host, queue=queue))
    if res.rowcount == 0:   # a first beat, or a new process under a name used before
        session.execute(delete(Worker).where(Worker.name == name))
        session.add(Worker(name=name, host=host, pid=pid, queue=queue, state=state,
                           started_at=now, beat_at=now))
    session.commit()


def remove(session: Session, name: str, pid: int) -> None:
    """A worker that shuts down takes its row with it."""
    session.execute(delete(Worker).where(Worker.name == name, Worker.pid == pid))
    session.commit()


def live(session: Session, stale_s: float, queue: str | None = None) -> list[dict]:
    """The workers whose last beat is within ``stale_s``, each with the job it runs (or None)."""
    cutoff = utcnow() - timedelta(seconds=stale_s)
    query = select(Worker).where(Worker.beat_at >= cutoff).order_by(Worker.started_at, Worker.name)
    if queue is not None:
        query = query.where(Worker.queue == queue)
    workers = session.scalars(query).all()
    running = dict(session.execute(select(Job.worker, Job.id).where(
        Job.status == "running", Job.worker.in_([w.name for w in workers]))).all())
    return [{"name": w.name, "host": w.host, "pid": w.pid, "queue": w.queue, "state": w.state,
             "started_at": as_utc(w.started_at), "beat_at": as_utc(w.beat_at), "job_id": running.get(w.name)}
            for w in workers]


def prune(session: Session, older_than_s: float) -> int:
    """Drop the rows of workers gone for longer than ``older_than_s`` (killed ones leave theirs)."""
    cutoff = utcnow() - timedelta(seconds=older_than_s)
    res = session.execute(delete(Worker).where(Worker.beat_at < cutoff))
    session.commit()
    return res.rowcount
