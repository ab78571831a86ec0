"""The embedded launcher (``python -m api.serve``, ``strider serve``): migrate the database,
start N worker processes (each started again if it dies), serve the API, stop the workers
on exit."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import subprocess
import sys
import threading
import time

log = logging.getLogger("strider.serve")


def die_with_parent() -> None:
    # Runs in the child before exec: if the launcher is killed outright (SIGKILL), Linux
    # sends the worker SIGTERM instead of leaving it orphaned.
    if sys.platform.startswith("linux"):
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def _worker_env(n: int) -> dict:
    if n > 1 and "NUMBA_NUM_THREADS" not in os.environ:
        # N workers on one machine share its cores instead of each starting one thread per core.
        return {"NUMBA_NUM_THREADS": str(max(1, (os.cpu_count() or 1) // n))}
    return {}


def start_worker(name: str, extra_env: dict) -> subprocess.Popen:
    env = {**os.environ, **extra_env, "STRIDER_WORKER_NAME": name}
    return subprocess.Popen([sys.executable, "-m", "workers"], env=env, preexec_fn=die_with_parent)


class WorkerPool:
    """The launcher's N workers, each started again when it dies (killed for memory, a
    crash): a queued job must not wait for a worker that is gone. A restart gets a new name
    (``worker-2.3@<launcher pid>``: slot 2, third start), since the dead one's name stays in
    the worker registry until its beats go stale. A worker that dies within
    ``QUICK_EXIT_S`` of its start waits longer each time before the next (up to 60 s)."""

    QUICK_EXIT_S = 30.0

    def __init__(self, n: int):
        self.extra = _worker_env(n)
        self.procs = [start_worker(f"worker-{k + 1}@{os.getpid()}", self.extra) for k in range(n)]
        self.starts = [1] * n
        self.started_at = [time.monotonic()] * n
        self.delay = [1.0] * n
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="worker-pool", daemon=True)
        self._thread.start()

    def _watch(self) -> None:
        # This thread must outlive the workers it starts: Linux sends a child its parent-death
        # signal when the *thread* that forked it ends. So it ends only at stop().
        while not self._stop.wait(1.0):
            for k, proc in enumerate(self.procs):
                if proc.poll() is not None and not self._stop.is_set():
                    try:
                        self._restart(k, proc.returncode)
                    except Exception:  # noqa: BLE001 — e.g. no memory to fork; next second
                        log.exception("starting worker %d again failed", k + 1)

    def _restart(self, k: int, code: int) -> None:
        quick = time.monotonic() - self.started_at[k] < self.QUICK_EXIT_S
        self.delay[k] = min(60.0, self.delay[k] * 2) if quick else 1.0
        log.warning("worker %d exited (status %s); starting it again in %.0f s", k + 1, code,
                    self.delay[k])
        if self._stop.wait(self.delay[k]):
            return
        self.starts[k] += 1
        self.started_at[k] = time.monotonic()
        self.procs[k] = start_worker(f"worker-{k + 1}.{self.starts[k]}@{os.getpid()}", self.extra)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        stop_workers(self.procs)


def _exit(signum, _frame) -> None:
    raise SystemExit(128 + signum)


def stop_workers(procs: list[subprocess.Popen], grace_s: float = 10.0) -> None:
    # SIGTERM lets a worker finish its current sweep loop politely; a solve that does not end
    # within the grace period is killed and, having been acked late, resumes from its checkpoint.
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="strider serve", description=__doc__)
    parser.add_argument("--host", help="default: STRIDER_HOST (127.0.0.1)")
    parser.add_argument("--port", type=int, help="default: STRIDER_PORT (8000)")
    parser.add_argument("--workers", type=int, default=1, help="worker processes to start (0: none)")
    parser.add_argument("--log-level", default="info")
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s")

    import uvicorn

    from api.app import create_app
    from storage.migrate import upgrade
    from storage.settings import get_settings

    settings = get_settings()
    settings.ensure_dirs()
    upgrade(settings.database_url)
    if args.workers:
        # Compile the kernels once here (seconds when Numba's cache is warm, minutes on a slow
        # machine's fresh checkout) so the workers load them from the cache instead of each
        # compiling them.
        from core.warm_up import warm_up
        warm_up()
    host, port = args.host or settings.host, args.port or settings.port
    # uvicorn re-raises the signal that stopped it once it is done; with this handler in place
    # that becomes SystemExit, so the finally below still stops the workers.
    signal.signal(signal.SIGTERM, _exit)
    pool = WorkerPool(args.workers)
    log.info("Strider on http://%s:%d (database %s, broker %s, %d worker(s))", host, port,
             settings.database_url.split("@")[-1], settings.broker_url.split("@")[-1], args.workers)
    try:
        # Bounded: open event streams would otherwise hold the shutdown until their jobs end.
        uvicorn.run(create_app(settings), host=host, port=port, log_level=args.log_level,
                    timeout_graceful_shutdown=5)
    finally:
        pool.stop()


if __name__ == "__main__":
    main()
