"""The worker registry: each worker process beats its row every second, so the API can tell
whether any worker will take the jobs it queues, and which job each one runs."""

from __future__ import annotations

import os
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import delete, select, update
from sqlalchemy.orm import Session

from storage.jobs import as_utc
from storage.models import WORKER_STATES, Job, Worker, utcnow

# How often a worker beats. Fixed, not derived from the stale limit, so that an API and a
# worker configured with different limits still agree while the API's limit is over a second.
BEAT_INTERVAL_S = 1.0


def stale_after(heartbeat_stale_s: float) -> float:
    """When a worker counts as gone: ten missed beats, or the job stale limit if shorter. A
    job waits the longer limit before it is taken over; the list need not."""
    return min(heartbeat_stale_s, 10 * BEAT_INTERVAL_S)


@dataclass(frozen=True)
class Process:
    """One worker process: the name it records on its jobs, where it runs, when it started."""

    name: str
    host: str
    pid: int
    queue: str
    started_at: datetime


def beat(session: Session, process: Process, state: str) -> None:
    """Record that ``process`` is alive (insert its row, or refresh it)."""
    assert state in WORKER_STATES
    mine = (Worker.host == process.host) & (Worker.pid == process.pid)
    res = session.execute(update(Worker).where(mine).values(state=state, beat_at=utcnow(),
                                                            name=process.name))
    if res.rowcount == 0:   # a first beat, or one after the API pruned a row gone stale
        session.add(Worker(host=process.host, pid=process.pid, name=process.name,
                           queue=process.queue, state=state, started_at=process.started_at,
                           beat_at=utcnow()))
    session.commit()


def remove(session: Session, process: Process) -> None:
    """A worker that shuts down takes its row with it."""
    session.execute(delete(Worker).where(Worker.host == process.host, Worker.pid == process.pid))
    session.commit()


def name_taken(session: Session, process: Process, stale_s: float) -> Worker | None:
    """Another live process under ``process``'s name: the two would be told apart nowhere
    (a job records its worker's name), so a second one must not start."""
    cutoff = utcnow() - timedelta(seconds=stale_s)
    rows = session.scalars(select(Worker).where(
        Worker.name == process.name, Worker.beat_at >= cutoff,
        ~((Worker.host == process.host) & (Worker.pid == process.pid)))).all()
    # a row of this host whose process has exited is no live worker, however fresh its beat
    # (a worker killed and restarted under its name at once was refused for 10 s)
    return next((w for w in rows if not (w.host == process.host and process_exited(w.pid))), None)


def process_exited(pid: int) -> bool:
    """Whether process ``pid`` of this host has exited (a zombie not yet reaped has too)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:                 # alive, another user's
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rpartition(")")[2].split()[0] in ("Z", "X")
    except (OSError, IndexError):
        return False


def live(session: Session, stale_s: float, queue: str | None = None) -> list[dict]:
    """The workers whose last beat is within ``stale_s``, oldest first, each with the job it
    runs: a running job under its name whose heartbeat is live too (a dead predecessor of the
    same name leaves a job whose heartbeat has stopped)."""
    cutoff = utcnow() - timedelta(seconds=stale_s)
    query = select(Worker).where(Worker.beat_at >= cutoff).order_by(Worker.started_at, Worker.pid)
    if queue is not None:
        query = query.where(Worker.queue == queue)
    workers = session.scalars(query).all()
    running = dict(session.execute(select(Job.worker, Job.id).where(
        Job.status == "running", Job.heartbeat_at >= cutoff,
        Job.worker.in_([w.name for w in workers]))).all())
    return [{"name": w.name, "host": w.host, "pid": w.pid, "queue": w.queue, "state": w.state,
             "started_at": as_utc(w.started_at), "beat_at": as_utc(w.beat_at),
             "job_id": running.get(w.name)} for w in workers]


def prune(session: Session, older_than_s: float) -> int:
    """Drop the rows of workers gone for longer than ``older_than_s`` (killed ones leave theirs)."""
    cutoff = utcnow() - timedelta(seconds=older_than_s)
    res = session.execute(delete(Worker).where(Worker.beat_at < cutoff))
    session.commit()
    return res.rowcount
