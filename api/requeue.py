"""A job is never lost: the API re-sends job ids the broker may have dropped.

At startup, and then every few seconds, queued jobs not sent for ``reenqueue_after_s`` are
sent again: every one whose send was never confirmed, and of the others only as many as the
broker lacks: with Q jobs waiting and M messages on the queue, the Q − M longest unsent (so
jobs waiting behind a busy worker pile up no duplicates).
Running jobs whose worker stopped beating are sent again too, up to ``max_retries`` times a
job; a job whose worker is lost once more fails. The duplicates that remain are harmless: a
worker claims a job in SQL before it runs it.
"""

from __future__ import annotations

import asyncio
import logging

from fastapi.concurrency import run_in_threadpool

from storage import artifacts, jobs, worker_registry
from storage.db import session_for
from storage.models import utcnow
from storage.queue import declare_queue, prune_delivered, send, waiting_messages
from storage.settings import Settings

log = logging.getLogger(__name__)


def resend(settings: Settings, job_ids: list[str]) -> int:
    """Send the jobs in turn; stops at the first the broker refuses (next round tries again)."""
    with session_for(settings.database_url) as session:
        for sent, job_id in enumerate(job_ids):
            if not send(settings.broker_url, settings.queue, session, job_id):
                return sent
    return len(job_ids)


def lost_messages(settings: Settings, session, older_than_s: float) -> list[str]:
    """Queued jobs to send again: each never confirmed sent, and of those sent over
    ``older_than_s`` ago (longest unsent first) as many as the queue lacks messages for, or
    all of them when the broker cannot be asked. Only jobs confirmed sent before the broker
    is read are counted against its messages: one being submitted meanwhile is not yet a
    message, and counting it would send an older job twice."""
    unsent = jobs.queued_unsent(session, older_than_s)
    sent = jobs.queued_sent(session, older_than_s)
    if not sent:                        # the usual round: nothing to ask the broker about
        return unsent
    asked_at = utcnow()
    found = waiting_messages(settings.broker_url, settings.queue)
    if found is None:
        return unsent + sent
    return unsent + sent[:max(0, jobs.waiting_sent_by(session, asked_at) - found)]


def resend_all_queued(settings: Settings) -> int:
    with session_for(settings.database_url) as session:
        return resend(settings, lost_messages(settings, session, 0))


def resend_due(settings: Settings) -> int:
    with session_for(settings.database_url) as session:
        closed = jobs.cancel_abandoned(session, settings.heartbeat_stale_s) + jobs.fail_exhausted(
            session, settings.heartbeat_stale_s, settings.max_retries)
        for job_id in closed:
            artifacts.remove_tree(settings.artifact_dir, job_id)   # dead workers' partial files
        due = jobs.abandoned_running(session, settings.reenqueue_after_s, settings.heartbeat_stale_s)
        due += lost_messages(settings, session, settings.reenqueue_after_s)
    sent = resend(settings, due)
    try:
        prune_delivered(settings.broker_url)
    except Exception as exc:  # noqa: BLE001 — the broker's file is busy; the next round prunes
        log.warning("pruning delivered broker messages failed: %s", exc)
    try:
        with session_for(settings.database_url) as session:
            worker_registry.prune(session, worker_registry.stale_after(settings.heartbeat_stale_s))
    except Exception as exc:  # noqa: BLE001 — e.g. a database not yet migrated to the registry
        log.warning("pruning the worker registry failed: %s", exc)
    return sent


async def loop(settings: Settings) -> None:
    every_s = max(0.5, min(5.0, settings.reenqueue_after_s / 2))
    # before the first submission's send races a starting worker's declaration of it
    await run_in_threadpool(declare_queue, settings.broker_url, settings.queue)
    try:
        n = await run_in_threadpool(resend_all_queued, settings)
        if n:
            log.info("re-enqueued %d queued job(s) at startup", n)
    except Exception:  # noqa: BLE001
        log.exception("startup re-enqueue failed")
    failing = Failing("periodic re-enqueue")
    while True:
        await asyncio.sleep(every_s)
        try:
            n = await run_in_threadpool(resend_due, settings)
            if n:
                log.info("re-enqueued %d job(s)", n)
            failing.ok()
        except Exception as exc:  # noqa: BLE001 — keep the loop alive through database blips
            failing.report(exc)


class Failing:
    """Logs a repeated failure once in full, not every round: an unmigrated database wrote a
    traceback every 5 s. It logs again when the error changes, and when it is over."""

    def __init__(self, what: str):
        self.what, self.last = what, None

    def report(self, exc: Exception) -> None:
        text = f"{type(exc).__name__}: {str(exc).strip().splitlines()[0][:300] if str(exc).strip() else ''}"
        if text != self.last:
            log.exception("%s failed (logged again when the error changes)", self.what)
        self.last = text

    def ok(self) -> None:
        if self.last is not None:
            log.info("%s works again", self.what)
        self.last = None
