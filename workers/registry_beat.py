"""The worker's own row in the worker registry (``storage.worker_registry``): registered as
the process starts (before its kernels load), refreshed every second by a thread, marked
ready when Celery takes jobs, removed when the process exits."""

from __future__ import annotations

import logging
import os
import socket
import threading

from storage import worker_registry
from storage.db import session_for
from storage.models import utcnow
from storage.settings import Settings

log = logging.getLogger(__name__)

# the running process's beat, for the Celery signal that marks it ready
current: "RegistryBeat | None" = None


class NameTaken(RuntimeError):
    """Another live worker already runs under this name."""


class RegistryBeat:
    def __init__(self, settings: Settings, name: str):
        self.settings = settings
        self.process = worker_registry.Process(name=name, host=socket.gethostname(),
                                               pid=os.getpid(), queue=settings.queue,
                                               started_at=utcnow())
        self.state = "starting"
        self._failing: str | None = None        # the last beat's error, logged once
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="registry-beat", daemon=True)

    def start(self) -> None:
        global current
        self._refuse_a_taken_name()
        self.beat()
        self._thread.start()
        current = self

    def ready(self) -> None:
        self.state = "ready"
        self.beat()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=10)
        try:
            with session_for(self.settings.database_url) as session:
                worker_registry.remove(session, self.process)
        except Exception as exc:  # noqa: BLE001 — the row goes stale and the API prunes it
            log.warning("removing worker %s from the registry failed: %s", self.process.name, exc)

    def beat(self) -> None:
        try:
            with session_for(self.settings.database_url) as session:
                worker_registry.beat(session, self.process, self.state)
        except Exception as exc:  # noqa: BLE001 — the database may blip; the next beat retries
            text = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
            if text != self._failing:       # once per kind of failure, not every second
                log.warning("registry beat of worker %s failed (%s); retrying every %g s",
                            self.process.name, text, worker_registry.BEAT_INTERVAL_S)
            self._failing = text
            return
        if self._failing:
            log.info("registry beat of worker %s works again", self.process.name)
        self._failing = None

    def _refuse_a_taken_name(self) -> None:
        try:
            with session_for(self.settings.database_url) as session:
                other = worker_registry.name_taken(session, self.process, worker_registry.stale_after(
                    self.settings.heartbeat_stale_s))
        except Exception as exc:  # noqa: BLE001 — cannot tell; the beats will keep trying
            log.warning("could not check the worker registry: %s", exc)
            return
        if other is not None:
            raise NameTaken(f"the worker name '{self.process.name}' is in use by a live worker "
                            f"(pid {other.pid} on {other.host}); jobs record their worker by "
                            "name, so give each worker its own (--name or STRIDER_WORKER_NAME)")

    def _run(self) -> None:
        while not self._stop.wait(worker_registry.BEAT_INTERVAL_S):
            self.beat()
