"""The worker-side Celery app. One job per worker process (solo pool); Numba threads inside."""

from __future__ import annotations

import atexit
import logging
import os

from celery import Celery
from celery.signals import worker_init, worker_ready, worker_shutting_down

from storage.queue import broker_transport_options
from storage.settings import get_settings
from workers.monitor import SHUTTING_DOWN

log = logging.getLogger(__name__)


def make_app() -> Celery:
    settings = get_settings()
    app = Celery("strider-worker", broker=settings.broker_url, include=["workers.tasks"])
    app.conf.update(
        task_default_queue=settings.queue,
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        worker_prefetch_multiplier=1,
        task_ignore_result=True,
        worker_hijack_root_logger=False,
        broker_transport_options=broker_transport_options(settings.broker_url),
        broker_connection_retry_on_startup=True,
    )
    return app


app = make_app()


@worker_init.connect
def _register(sender=None, **_kwargs) -> None:
    # A worker started by Celery's own command line (celery -A workers.celery_app worker)
    # registers here; python -m workers has registered before its imports.
    from workers import registry_beat
    if registry_beat.current is not None:
        return
    _refuse_a_pool_of_several(sender)
    from workers.tasks import worker_name
    name = worker_name()
    os.environ["STRIDER_WORKER_NAME"] = name        # the same name on the jobs it runs
    try:
        registry_beat.RegistryBeat(get_settings(), name).start()
    except registry_beat.NameTaken as exc:
        log.error("%s", exc)
        raise SystemExit(2) from None   # Celery logs and swallows a receiver's Exception
    atexit.register(registry_beat.current.stop)


def _refuse_a_pool_of_several(worker) -> None:
    """A worker runs one job at a time in its own process (the solo pool). In a prefork pool
    every child that ran a job died: the kernels warmed up in the parent start Numba's OpenMP
    threads, which a forked child may not use."""
    from celery.concurrency import get_implementation
    from celery.concurrency.solo import TaskPool as SoloPool

    pool = get_implementation(getattr(worker, "pool_cls", None) or "prefork")
    if pool is not SoloPool:
        log.error("a Strider worker runs one job per process: start Celery with --pool=solo "
                  "(the pool asked for is %s), or use `strider worker`", pool.__module__)
        raise SystemExit(2)      # Celery logs and swallows a receiver's Exception


@worker_init.connect
def _warm_up(**_kwargs) -> None:
    # Compile (or load from Numba's cache) every kernel before the first job arrives; the
    # worker registry says "starting" meanwhile.
    # Celery logs and forgets an exception of this receiver, and a SIGTERM raised inside
    # Numba's compiler callbacks can be swallowed: either way the worker would go on to take
    # jobs. A failed warm-up, or a stop asked for during it, ends the worker instead.
    from core.warm_up import warm_up
    from workers.provenance import code_version
    # The code this process loads now is the code its results come from: read the checkout's
    # version here, not at the first job, after which a commit would be recorded instead.
    code_version()
    log.info("warming up the solver kernels")
    try:
        warm_up()
    except Exception:
        log.exception("warming up the solver kernels failed; the worker stops")
        raise SystemExit(1) from None
    finally:
        if SHUTTING_DOWN.is_set():
            log.info("asked to stop while warming up; the worker stops")
            raise SystemExit(143)


@worker_ready.connect
def _mark_ready(**_kwargs) -> None:
    from workers import registry_beat
    if registry_beat.current is not None:
        registry_beat.current.ready()


@worker_shutting_down.connect
def _stop_running_job(**_kwargs) -> None:
    SHUTTING_DOWN.set()
