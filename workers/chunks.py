"""Chunked experiments: the job's worker offers every chunk to the queue, runs whichever
chunks nobody has taken, waits for the rest and merges them.

A chunk is claimed by creating ``chunks/<i>.claim`` (holding the claimant's name, host and
process id) exclusively in the job's artifact folder and finished by writing
``chunks/<i>.npz`` atomically. A claim without its result may be taken again once its
claimant has left the worker registry or, on the same host, its process has exited (at once,
where the registry drops a dead worker after its stale limit), or after ``STALE_S`` where the
registry cannot be read.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import time
from pathlib import Path

import numpy as np

from storage import worker_registry
from storage.db import session_for
from storage.queue import enqueue_chunk
from storage.settings import Settings

log = logging.getLogger(__name__)
STALE_S = 600.0
POLL_S = 0.2


folder_name = "chunks"


def folder(settings: Settings, job_id: str) -> Path:
    return settings.artifact_dir / job_id / folder_name


def live_workers(settings: Settings) -> set[str] | None:
    """The names of the workers beating now; None when the registry cannot be read."""
    try:
        with session_for(settings.database_url) as session:
            return {w["name"] for w in worker_registry.live(
                session, worker_registry.stale_after(settings.heartbeat_stale_s))}
    except Exception as exc:  # noqa: BLE001 — fall back on the claims' age
        log.warning("could not read the worker registry: %s", exc)
        return None


def _abandoned(path: Path, live: set[str] | None, grace_s: float) -> bool:
    """Whether the claim at ``path`` belongs to a worker that died."""
    name, _, where = path.read_text().partition("\n")
    if _exited(where):
        return True
    age = time.time() - path.stat().st_mtime
    if live is None or age < grace_s:       # a claimant a moment old may not have beaten yet
        return age > STALE_S
    return name not in live


def _exited(where: str) -> bool:
    """Whether the claim's "host pid" names a process of this host that is gone."""
    host, _, pid = where.rpartition(" ")
    return host == socket.gethostname() and pid.isdigit() and worker_registry.process_exited(int(pid))


def _claim(path: Path, worker: str, live: set[str] | None = None, grace_s: float = 0.0) -> bool:
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        if _abandoned(path, live, grace_s):  # its worker died: take it over
            log.warning("taking over chunk claim %s of a worker that is gone", path)
            path.unlink(missing_ok=True)
            return _claim(path, worker)
        return False
    with os.fdopen(fd, "w") as f:
        f.write(f"{worker}\n{socket.gethostname()} {os.getpid()}")
    return True


def run_one(settings: Settings, job_id: str, experiment, params: dict, prepared,
            index: int, worker: str, live: set[str] | None = None) -> bool:
    """Run chunk ``index`` unless it is done or claimed by a live worker (``live``: the
    registry's names; None trusts every claim younger than ``STALE_S``); True when this call
    ran it."""
    where = folder(settings, job_id)
    result = where / f"{index}.npz"
    grace = worker_registry.stale_after(settings.heartbeat_stale_s)
    try:
        if result.exists() or not _claim(where / f"{index}.claim", worker, live, grace):
            return False
    except FileNotFoundError:  # the job merged its chunks and removed the folder already
        return False
    arrays = experiment.run_chunk(params, prepared, index)
    tmp = where / f"{index}.tmp.npz"
    try:
        np.savez(tmp, **arrays)
        os.replace(tmp, result)
    except FileNotFoundError:  # the job ended (cancelled, failed) and its chunks went meanwhile
        return False
    return True


def run_in_chunks(settings: Settings, job_id: str, experiment, params: dict, inputs: dict,
                  monitor, worker: str):
    """Offer every chunk to the queue, take part in the work, then merge in order; the
    summary gains ``chunk_workers``, how many workers ran chunks."""
    prepared = experiment.prepared(params, inputs)
    from core.dp.problem import SolveCancelled

    n = experiment.chunks(params)
    where = folder(settings, job_id)
    where.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        try:
            enqueue_chunk(settings.broker_url, settings.queue, job_id, i)
        except Exception:  # noqa: BLE001 — this worker runs whatever nobody else takes
            log.warning("could not offer chunk %d of job %s; running it here", i, job_id)
    started, live, read_at = time.monotonic(), None, -math.inf
    while True:
        done = [i for i in range(n) if (where / f"{i}.npz").exists()]
        monitor.report({"iteration": len(done), "chunks": n, "elapsed_s": time.monotonic() - started})
        if len(done) == n:
            break
        if monitor.should_stop():
            raise SolveCancelled(f"cancelled with {len(done)} of {n} chunks done")
        if time.monotonic() - read_at >= worker_registry.BEAT_INTERVAL_S:   # not every poll
            live, read_at = live_workers(settings), time.monotonic()
        if not any(run_one(settings, job_id, experiment, params, prepared, i, worker, live)
                   for i in range(n) if i not in done):
            time.sleep(POLL_S)
    parts = []
    for i in range(n):
        with np.load(where / f"{i}.npz") as data:
            parts.append({k: data[k] for k in data.files})
    outcome = experiment.merge(params, parts)
    outcome.summary["chunk_workers"] = len({(where / f"{i}.claim").read_text() for i in range(n)})
    for path in where.iterdir():
        path.unlink()
    where.rmdir()
    return outcome
