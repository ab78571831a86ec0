"""The producer side of the job queue: the API sends job ids by task name only,
so it never imports the workers' code."""

from __future__ import annotations

import logging
import time
from functools import lru_cache

from celery import Celery

log = logging.getLogger(__name__)

RUN_JOB = "strider.run_job"
RUN_CHUNK = "strider.run_chunk"


def broker_transport_options(broker_url: str) -> dict:
    if broker_url.startswith("sqla+sqlite"):
        # Passed on to create_engine: wait on SQLite's lock instead of failing.
        return {"connect_args": {"timeout": 30}}
    return {}


@lru_cache
def _broker_engine(broker_url: str):
    from sqlalchemy import create_engine
    return create_engine(broker_url.removeprefix("sqla+"),
                         **broker_transport_options(broker_url))


def prune_delivered(broker_url: str) -> int:
    """Delete the messages kombu's SQLAlchemy transport has delivered: it keeps each one
    (visible false) for ever, so the embedded broker's table grew with every job and resend.
    Other brokers drop what they deliver. Returns how many went."""
    if not broker_url.startswith("sqla+"):
        return 0
    from sqlalchemy import inspect, text
    with _broker_engine(broker_url).begin() as conn:
        if not inspect(conn).has_table("kombu_message"):
            return 0
        return conn.execute(text("DELETE FROM kombu_message WHERE visible = :no"),
                            {"no": False}).rowcount


@lru_cache
def producer(broker_url: str, queue: str) -> Celery:
    app = Celery("strider-api", broker=broker_url, set_as_current=False)
    app.conf.update(
        task_default_queue=queue,
        broker_transport_options=broker_transport_options(broker_url),
        broker_connection_timeout=5,
        broker_connection_retry_on_startup=False,
    )
    return app


def enqueue(broker_url: str, queue: str, job_id: str) -> None:
    """Put ``job_id`` on the queue; raises if the broker cannot be reached."""
    producer(broker_url, queue).send_task(
        RUN_JOB, args=[job_id], queue=queue, ignore_result=True,
        retry=True, retry_policy={"max_retries": 2, "interval_start": 0.2, "interval_step": 0.5})


def send(broker_url: str, queue: str, session, job_id: str) -> bool:
    """Send a queued job and record the confirmed send (``enqueued_at``); False, with a
    warning, when the broker cannot be reached (the API's resend loop sends it later)."""
    from storage import jobs
    try:
        enqueue(broker_url, queue, job_id)
    except Exception as exc:  # noqa: BLE001 — the broker is down
        log.warning("sending job %s failed: %s", job_id, exc)
        return False
    jobs.mark_enqueued(session, job_id)
    return True


def enqueue_chunk(broker_url: str, queue: str, job_id: str, index: int) -> None:
    """Offer chunk ``index`` of a chunked job to any idle worker."""
    producer(broker_url, queue).send_task(RUN_CHUNK, args=[job_id, index], queue=queue,
                                          ignore_result=True)


def declare_queue(broker_url: str, queue: str, tries: int = 5) -> bool:
    """Create ``queue`` on the broker unless it exists; False when the broker cannot be
    reached (the caller goes on: Celery retries the connection itself).

    On kombu's SQLAlchemy transport the first declaration inserts the queue's row, and two
    processes declaring it at once (workers started together on a fresh broker) make one
    fail on the unique name: a Celery worker stops for good on that error. Declared here
    first, with retries, the loser finds the winner's row.
    """
    for attempt in range(tries):
        with producer(broker_url, queue).connection_for_write() as conn:
            try:
                conn.ensure_connection(max_retries=1, timeout=5)
            except Exception:  # noqa: BLE001 — unreachable: no race to retry; Celery waits
                return False
            try:
                conn.default_channel.queue_declare(queue=queue, durable=True, auto_delete=False)
                return True
            except Exception:  # noqa: BLE001 — the race lost: the winner's row is there now
                pass
        time.sleep(0.2 * (attempt + 1))
    return False


def waiting_messages(broker_url: str, queue: str) -> int | None:
    """How many messages wait on ``queue`` (not those a worker holds); None when the broker
    cannot say (it is down)."""
    from kombu.exceptions import ChannelError
    try:
        with producer(broker_url, queue).connection_for_read() as conn:
            conn.ensure_connection(max_retries=1, timeout=5)
            try:
                return conn.default_channel.queue_declare(queue=queue, passive=True).message_count
            except ChannelError:        # Redis: an empty queue has no key, so "no queue"
                return 0
    except Exception:  # noqa: BLE001 — unreachable broker: the caller sends what is due
        return None


def ping(broker_url: str, queue: str) -> None:
    """Raise if the broker does not answer."""
    with producer(broker_url, queue).connection_for_write() as conn:
        conn.ensure_connection(max_retries=1, timeout=5)
