"""The worker's own beat in the worker registry (``storage.worker_registry``): a thread that
refreshes the worker's row every few seconds, from start-up (while its kernels compile) to
shutdown, when the row is removed."""

from __future__ import annotations

import logging
import os
import socket
import threading

from storage import worker_registry
from storage.db import session_for
from storage.settings import Settings

log = logging.getLogger(__name__)


class RegistryBeat:
    def __init__(self, settings: Settings, name: str):
        self.settings, self.name = settings, name
        self.host, self.pid = socket.gethostname(), os.getpid()
        self.state = "starting"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="registry-beat", daemon=True)

    def start(self) -> None:
        self.beat()
        self._thread.start()

    def ready(self) -> None:
        self.state = "ready"
        self.beat()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10)
        try:
            with session_for(self.settings.database_url) as session:
                worker_registry.remove(session, self.name, self.pid)
        except Exception:  # noqa: BLE001 — the row goes stale and is pruned by the API
            log.exception("removing worker %s from the registry failed", self.name)

    def beat(self) -> None:
        try:
            with session_for(self.settings.database_url) as session:
                worker_registry.beat(session, self.name, host=self.host, pid=self.pid,
                                     queue=self.settings.queue, state=self.state)
        except Exception:  # noqa: BLE001 — the database may blip; the next beat retries
            log.exception("registry beat of worker %s failed", self.name)

    def _run(self) -> None:
        every_s = worker_registry.beat_interval(self.settings.heartbeat_stale_s)
        while not self._stop.wait(every_s):
            self.beat()
