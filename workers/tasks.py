"""The task ``strider.run_job(job_id)``: claim the job in SQL, run it, record the outcome."""

from __future__ import annotations

import logging
import os
import socket
import time
import traceback
from contextlib import contextmanager

import numpy as np
from sqlalchemy.exc import InterfaceError, OperationalError

from storage import artifacts, jobs
from storage.db import session_for
from storage.queue import RUN_CHUNK, RUN_JOB, send
from storage.models import TERMINAL_STATUSES
from storage.settings import Settings, get_settings
from workers import checkpoint, chunks
from workers.celery_app import app
from workers.monitor import SHUTTING_DOWN, JobMonitor
from workers.provenance import code_version

log = logging.getLogger(__name__)


def worker_name() -> str:
    return os.environ.get("STRIDER_WORKER_NAME") or f"{socket.gethostname()}:{os.getpid()}"


@app.task(name=RUN_JOB, ignore_result=True)
def run_job(job_id: str) -> str:
    """Run one job. Returns the terminal status, or "skipped" when another delivery owns it."""
    return execute(get_settings(), job_id, worker_name())


def execute(settings: Settings, job_id: str, worker: str) -> str:
    if SHUTTING_DOWN.is_set():  # a delivery that arrived while stopping: leave it queued in SQL
        log.info("shutting down; leaving job %s for another worker", job_id)
        return "skipped"
    with session_for(settings.database_url) as session:
        if not jobs.claim(session, job_id, worker, code_version(), settings.heartbeat_stale_s,
                          settings.max_retries):
            log.info("job %s not claimable (done, cancelled, unknown or owned); skipping", job_id)
            return "skipped"
        job = jobs.get(session, job_id)
        kind, spec, spec_hash, attempt = job.kind, job.spec, job.spec_hash, job.attempts

    with JobMonitor(settings.database_url, job_id, worker, max_run_s=settings.max_run_s) as monitor:
        status, result, error, entries = "failed", None, None, {}
        try:
            run = {"dp": run_dp, "ddp": run_ddp, "pi2": run_pi2}.get(kind, run_experiment)
            summary, arrays = run(settings, job_id, spec, monitor)
            provenance = {"job_id": job_id, "spec_hash": spec_hash, "code_version": code_version(),
                          "seed": seed_of(spec)}
            monitor.flush()                 # do not write for a job another worker now owns
            if monitor.lost:
                raise JobLost()
            entries = write_artifacts(settings, job_id, attempt, arrays, provenance)
            result, status = {**summary, **provenance}, "succeeded"
        except Exception as exc:  # noqa: BLE001 — every failure is recorded, the worker stays up
            from core.dp.problem import SolveCancelled
            if isinstance(exc, JobLost) or (isinstance(exc, SolveCancelled) and monitor.lost):
                status = "lost"
            elif isinstance(exc, SolveCancelled) and monitor.cancelled:
                status, error = "cancelled", str(exc) or "cancelled"
            elif isinstance(exc, SolveCancelled) and monitor.timed_out:
                error = (f"stopped at the run-time limit of {settings.max_run_s:g} s "
                         f"(STRIDER_MAX_RUN_S); the solve reported: {exc}")
            elif isinstance(exc, SolveCancelled):
                status = "interrupted"
            else:
                log.error("job %s failed:\n%s", job_id, traceback.format_exc())
                error = f"{type(exc).__name__}: {exc}"
    if status == "lost":
        artifacts.remove_tree(settings.artifact_dir, attempt_folder(job_id, attempt))
        with session_for(settings.database_url) as session:
            job = jobs.get(session, job_id)
            if job is None or job.status in TERMINAL_STATUSES:   # a checkpoint written since
                checkpoint.remove_all(settings.artifact_dir, job_id)
        # logged once its files are gone, so that the line means the attempt left nothing
        log.warning("job %s was taken over by another worker; this attempt stopped", job_id)
        return status
    if status == "interrupted":
        with session_for(settings.database_url) as session:
            jobs.release(session, job_id, worker)
            log.info("worker shutting down: job %s handed back to the queue", job_id)
            _send_again(settings, session, job_id)
        return status
    try:
        owned = _record(settings, job_id, worker, status, result=jsonable(result), error=error,
                        progress=monitor.latest, artifacts=entries)
    except UNREACHABLE:
        # the job stays running with no heartbeat: once stale, another worker resumes it
        # from its checkpoint (this attempt's files are its own folder's, removed then)
        log.exception("job %s: its outcome (%s) could not be recorded; the database stayed "
                      "unreachable", job_id, status)
        return "unrecorded"
    except Exception as exc:  # noqa: BLE001 — e.g. a summary the database cannot store
        log.exception("recording the outcome of job %s failed", job_id)
        status = "failed"
        owned = _record(settings, job_id, worker, status,
                        error=f"recording the result failed: {type(exc).__name__}: {exc}")
    if not owned:  # the checkpoint now belongs to the worker that took the job over
        artifacts.remove_tree(settings.artifact_dir, attempt_folder(job_id, attempt))
        log.warning("job %s was taken over by another worker; outcome %s dropped", job_id, status)
        return status
    checkpoint.remove_all(settings.artifact_dir, job_id)
    remove_other_attempts(settings, job_id, attempt)
    if status != "succeeded":       # arrays written before a failure are registered nowhere
        artifacts.remove_tree(settings.artifact_dir, attempt_folder(job_id, attempt))
        artifacts.remove_tree(settings.artifact_dir, f"{job_id}/{chunks.folder_name}")  # unmerged chunks
    return status


# what a database that is down, restarting or dropping connections raises: no fault of the job
UNREACHABLE = (OperationalError, InterfaceError)
RECORD_PATIENCE_S = 120.0


def _record(settings: Settings, job_id: str, worker: str, status: str, **fields) -> bool:
    """``jobs.finish`` in a session of its own, tried again while the database cannot be
    reached (up to RECORD_PATIENCE_S, or until the worker is told to stop): an outage at the
    moment a job ends would otherwise throw its result away."""
    deadline, delay = time.monotonic() + RECORD_PATIENCE_S, 0.5
    while True:
        try:
            with session_for(settings.database_url) as session:
                return jobs.finish(session, job_id, worker, status, **fields)
        except UNREACHABLE as exc:
            if time.monotonic() + delay > deadline or SHUTTING_DOWN.is_set():
                raise
            log.warning("job %s: the database is unreachable (%s); recording its outcome again "
                        "in %.1f s", job_id, str(exc).splitlines()[0][:200], delay)
            time.sleep(delay)
            delay = min(2 * delay, 10.0)


class JobLost(Exception):
    """The worker no longer owns its job (it was paused past the stale limit and another
    worker took the job over, or the job ended): it writes nothing more."""


def _send_again(settings: Settings, session, job_id: str) -> None:
    """Send a job handed back to the queue at once, so that an idle worker takes it now (the
    API's resend loop would wait ``reenqueue_after_s`` from the job's creation, and takes
    over if this send fails)."""
    job = jobs.get(session, job_id)
    if job is None or job.status != "queued":       # cancelled meanwhile
        return
    if send(settings.broker_url, settings.queue, session, job_id):
        log.info("job %s sent again for another worker", job_id)


def attempt_folder(job_id: str, attempt: int) -> str:
    """Where an attempt writes its artifacts: its own folder, so that a worker that lost the
    job (paused, then resumed) never overwrites the files of the attempt that finished it."""
    return f"{job_id}/attempt-{attempt}"


def remove_other_attempts(settings: Settings, job_id: str, attempt: int) -> None:
    """The partial files of earlier attempts (their workers died) once this one finished."""
    for folder in (settings.artifact_dir / job_id).glob("attempt-*"):
        if folder.name != f"attempt-{attempt}":
            artifacts.remove_tree(settings.artifact_dir, f"{job_id}/{folder.name}")


@app.task(name=RUN_CHUNK, ignore_result=True)
def run_chunk(job_id: str, index: int) -> str:
    """Run one chunk of a chunked experiment if no other worker has it yet."""
    settings = get_settings()
    with session_for(settings.database_url) as session:
        job = jobs.get(session, job_id)
        if job is None or job.status != "running":
            return "skipped"
    experiment, params, prepared = _chunk_context(settings, job_id)
    ran = chunks.run_one(settings, job_id, experiment, params, prepared, index, worker_name())
    if ran:
        _drop_chunks_of_an_ended_job(settings, job_id)
    return "done" if ran else "skipped"


def _drop_chunks_of_an_ended_job(settings: Settings, job_id: str) -> None:
    """A chunk that ran on while its job was cancelled or failed: the job's worker removed the
    chunks already, but a claim made during that removal kept the folder, and the chunk landed
    in it (seen in CI: its files stayed for good). Whoever writes last removes them."""
    with session_for(settings.database_url) as session:
        job = jobs.get(session, job_id)
        ended = job is None or job.status in ("cancelled", "failed")
    if ended:
        artifacts.remove_tree(settings.artifact_dir, f"{job_id}/{chunks.folder_name}")


_CHUNK_CONTEXT: dict[str, tuple] = {}


def _chunk_context(settings: Settings, job_id: str):
    """A chunked job's recipe, params and prepared inputs, built once per worker process
    (a worker takes many chunks of the same job in a row; only the newest job is kept)."""
    if job_id not in _CHUNK_CONTEXT:
        _CHUNK_CONTEXT.clear()
        _CHUNK_CONTEXT[job_id] = _build_chunk_context(settings, job_id)
    return _CHUNK_CONTEXT[job_id]


def _build_chunk_context(settings: Settings, job_id: str):
    from core.experiments import get_experiment

    with session_for(settings.database_url) as session:
        spec = dict(jobs.get(session, job_id).spec)
    experiment = get_experiment(spec["name"])
    params = experiment.validate(spec.get("params") or {})
    inputs = load_inputs(settings, *experiment.inputs(params))
    return experiment, params, experiment.prepared(params, inputs)


def seed_of(spec: dict):
    if spec.get("kind") == "dp":
        return (spec.get("actions") or {}).get("seed")
    if spec.get("kind") == "pi2":
        return spec.get("seed", 0)
    return (spec.get("params") or {}).get("seed")


def run_dp(settings: Settings, job_id: str, spec: dict, monitor: JobMonitor):
    from core.dp.solver import solve
    from core.dp.spec import problem_from_spec, result_artifacts

    problem = problem_from_spec(spec)
    ckpts = _checkpoints(settings, job_id, monitor)
    initial, start = ckpts.resume("", problem.grid.size)
    with _saving_on_shutdown(ckpts, monitor):
        result = solve(problem, progress=ckpts.progress(""), should_stop=monitor.should_stop,
                       initial=initial, start_iteration=start)
    summary = {"iterations": result.iterations, "residual": result.residual,
               "residual_floor": result.residual_floor,
               "converged": bool(result.converged), "wall_s": result.wall_s,
               "states": problem.grid.size, "backups": int(result.backups),
               "backups_per_s": result.backups_per_s,
               "cached_transitions": bool(result.cached_transitions),
               "resumed_from": start if initial is not None else None}
    return summary, result_artifacts(problem, result)


def run_ddp(settings: Settings, job_id: str, spec: dict, monitor: JobMonitor):
    from core.ddp import solve
    from core.ddp.spec import problem_from_spec, result_artifacts, summary

    def progress(iteration, cost):
        monitor.report({"iteration": iteration, "cost": cost})

    result = solve(problem_from_spec(spec), progress=progress, should_stop=monitor.should_stop)
    return summary(result), result_artifacts(spec, result)


def run_pi2(settings: Settings, job_id: str, spec: dict, monitor: JobMonitor):
    """PI²-WG learning of a RABBIT gait; ``continue_from``'s gait and x0 start it. A
    cancelled or shut-down learning raises ``core.pi2.LearningStopped``, a SolveCancelled,
    so it ends cancelled (or goes back to the queue) like any solve."""
    from core.pi2.spec import run

    inputs = None
    if spec.get("continue_from"):
        inputs = pi2_continuation(settings, spec["continue_from"])

    def progress(update, cost, rho):
        monitor.report({"update": update, "cost": cost, "rho": rho})

    summary, arrays = run(spec, inputs, progress=progress, should_stop=monitor.should_stop)
    return {**summary, "continued_from": spec.get("continue_from")}, arrays


def run_experiment(settings: Settings, job_id: str, spec: dict, monitor: JobMonitor):
    from core.experiments import get_experiment

    experiment = get_experiment(spec["name"])
    params = experiment.validate(spec.get("params") or {})
    extra = {}
    ckpts = _checkpoints(settings, job_id, monitor)
    if experiment.resumable:
        extra["checkpoints"] = ckpts
    if experiment.inputs is not None:
        extra["inputs"] = load_inputs(settings, *experiment.inputs(params))
    with _saving_on_shutdown(ckpts, monitor):
        if experiment.chunks is not None:
            outcome = chunks.run_in_chunks(settings, job_id, experiment, params, extra["inputs"],
                                           monitor, worker_name())
        else:
            outcome = experiment.run(params, progress=monitor.report,
                                     should_stop=monitor.should_stop, **extra)
    return dict(outcome.summary), outcome.artifacts


def pi2_continuation(settings: Settings, source: str) -> dict:
    """The gait and x0 a ``continue_from`` job left (``core.pi2.spec.continuation``)."""
    from core.pi2.spec import continuation, continuation_names

    with session_for(settings.database_url) as session:
        job = jobs.get(session, source)
        stored = {a.name for a in job.artifacts} if job is not None else set()
    names = continuation_names(stored)
    loaded = load_inputs(settings, source, names)
    return continuation({n: loaded[n][0] for n in names})


def load_inputs(settings: Settings, source: str, names: list[str]) -> dict:
    """{name: (array, axes)} of a finished job's artifacts and ``"__spec__"``, its spec."""
    with session_for(settings.database_url) as session:
        job = jobs.get(session, source)
        if job is None:     # deleted between this job's submission and its start
            raise ValueError(f"job {source}, which this job reads, no longer exists (deleted)")
        found = {a.name: (a.path, a.axes) for a in job.artifacts}
        spec = dict(job.spec)
    missing = [n for n in names if n not in found]
    if missing:
        raise ValueError(f"job {source} has no artifact(s) {missing}")
    loaded = {n: (artifacts.read_array(settings.artifact_dir, found[n][0]), found[n][1])
              for n in names}
    return {**loaded, "__spec__": spec}


def _checkpoints(settings: Settings, job_id: str, monitor: JobMonitor) -> checkpoint.Checkpoints:
    return checkpoint.Checkpoints(settings.artifact_dir, job_id, monitor.report,
                                  settings.checkpoint_every_s)


@contextmanager
def _saving_on_shutdown(ckpts: checkpoint.Checkpoints, monitor: JobMonitor):
    """A solve stopped because the worker shuts down keeps its newest tables."""
    from core.dp.problem import SolveCancelled

    try:
        yield
    except SolveCancelled:
        if not (monitor.cancelled or monitor.timed_out or monitor.lost):
            ckpts.save_latest()
        raise


def write_artifacts(settings: Settings, job_id: str, attempt: int, arrays: dict,
                    provenance: dict) -> dict:
    """Write the arrays into the attempt's folder; their entries are registered when the job
    finishes."""
    folder = attempt_folder(job_id, attempt)
    return {name: artifacts.write_array(settings.artifact_dir, f"{folder}/{name}.zarr",
                                        np.asarray(array), axes, {**(extra or {}), **provenance})
            for name, (array, axes, extra) in arrays.items()}


def jsonable(value):
    """Plain JSON from a recipe's summary: numpy scalars and arrays unwrapped, non-finite -> None."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
