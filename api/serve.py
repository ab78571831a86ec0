"""The embedded launcher (``python -m api.serve``, ``strider serve``): migrate the database,
start N worker processes, serve the API, stop the workers on exit."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import subprocess
import sys

log = logging.getLogger("strider.serve")


def die_with_parent() -> None:
    # Runs in the child before exec: if the launcher is killed outright (SIGKILL), Linux
    # sends the worker SIGTERM instead of leaving it orphaned.
    if sys.platform.startswith("linux"):
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def start_workers(n: int) -> list[subprocess.Popen]:
    procs = []
    threads = {}
    if n > 1 and "NUMBA_NUM_THREADS" not in os.environ:
        # N workers on one machine share its cores instead of each starting one thread per core.
        threads = {"NUMBA_NUM_THREADS": str(max(1, (os.cpu_count() or 1) // n))}
    for k in range(n):
        env = {**os.environ, **threads, "STRIDER_WORKER_NAME": f"worker-{k + 1}@{os.getpid()}"}
        procs.append(subprocess.Popen([sys.executable, "-m", "workers"], env=env,
                                      preexec_fn=die_with_parent))
    return procs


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
        # Compile the kernels once here (seconds when Numba's cache is warm, ~30 s on a fresh
        # checkout) so the workers load them from the cache instead of each compiling them.
        from core.dp.solver import warm_up
        from core.pi2.spec import warm_up as warm_up_pi2
        warm_up()
        warm_up_pi2()
    host, port = args.host or settings.host, args.port or settings.port
    # uvicorn re-raises the signal that stopped it once it is done; with this handler in place
    # that becomes SystemExit, so the finally below still stops the workers.
    signal.signal(signal.SIGTERM, _exit)
    procs = start_workers(args.workers)
    log.info("Strider on http://%s:%d (database %s, broker %s, %d worker(s))", host, port,
             settings.database_url.split("@")[-1], settings.broker_url.split("@")[-1], len(procs))
    try:
        # Bounded: open event streams would otherwise hold the shutdown until their jobs end.
        uvicorn.run(create_app(settings), host=host, port=port, log_level=args.log_level,
                    timeout_graceful_shutdown=5)
    finally:
        stop_workers(procs)


if __name__ == "__main__":
    main()
