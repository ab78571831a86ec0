"""A running job's link to its SQL record: progress, heartbeat, the cancel flag and whether
the worker still owns the job.

A background thread writes the newest progress and a heartbeat every ``interval`` seconds
and reads ``cancel_requested``, so the solve loop itself never waits on the database and
the heartbeat keeps beating during long sweeps.
"""

from __future__ import annotations

import logging
import math
import threading
import time

from storage import jobs
from storage.db import session_for

log = logging.getLogger(__name__)

# Set when the worker process is asked to stop: the running solve stops at its next sweep
# and its job goes back to the queue to be resumed elsewhere.
SHUTTING_DOWN = threading.Event()


def progress_dict(progress) -> dict:
    """JSON-ready progress from a core ``SweepProgress`` (or a recipe's dict)."""
    if isinstance(progress, dict):
        raw = dict(progress)
    else:
        raw = {"iteration": progress.iteration, "residual": progress.residual,
               "elapsed_s": progress.elapsed_s, "eta_s": progress.eta_s}
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in raw.items()
            if isinstance(v, (int, float, str, bool, type(None)))}


class JobMonitor:
    def __init__(self, database_url: str, job_id: str, worker: str, interval: float = 0.5,
                 max_run_s: float | None = None):
        self.database_url, self.job_id, self.worker, self.interval = database_url, job_id, worker, interval
        self.max_run_s, self.timed_out = max_run_s, False
        self._started = time.monotonic()
        self._latest: dict | None = None
        self._written: dict | None = None
        self._cancel = threading.Event()
        self._lost = threading.Event()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name=f"monitor-{job_id}", daemon=True)

    def __enter__(self) -> "JobMonitor":
        self._thread.start()
        return self

    def __exit__(self, *_exc) -> None:
        self._stop.set()
        self._thread.join(timeout=10)

    def report(self, progress) -> None:
        with self._lock:
            self._latest = progress_dict(progress)

    @property
    def latest(self) -> dict | None:
        with self._lock:
            return self._latest

    def should_stop(self) -> bool:
        """A cancel or a shutdown stops the job; so does running past ``max_run_s``, which
        then sets ``timed_out`` (the reason is fixed when the stop is asked for)."""
        if self._cancel.is_set() or self._lost.is_set() or SHUTTING_DOWN.is_set():
            return True
        if self.max_run_s is not None and time.monotonic() - self._started > self.max_run_s:
            self.timed_out = True
        return self.timed_out

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    @property
    def lost(self) -> bool:
        """Another worker took the job over (this one was paused past the stale limit), or it
        is no longer running: this worker must write nothing more for it."""
        return self._lost.is_set()

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            self.flush()

    def flush(self) -> None:
        latest = self.latest
        changed = latest if latest != self._written else None
        try:
            with session_for(self.database_url) as session:
                cancel, owned = jobs.heartbeat(session, self.job_id, self.worker, changed)
            if cancel:
                self._cancel.set()
            if not owned:
                self._lost.set()
            self._written = latest
        except Exception:  # the database may blip; the next beat retries
            log.exception("heartbeat of job %s failed", self.job_id)
