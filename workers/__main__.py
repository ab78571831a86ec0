"""``python -m workers``: start one worker process on the configured broker and queue."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import socket
import sys


def _exit_at_once(signum, _frame) -> None:
    # Until Celery installs its own handlers (while the kernels load), a SIGTERM or SIGINT
    # still unwinds through main's finally, so the worker leaves the registry. The flag
    # stops it after the warm-up where the exit was swallowed (in a C callback).
    from workers.monitor import SHUTTING_DOWN
    SHUTTING_DOWN.set()
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="strider worker", description=__doc__)
    parser.add_argument("--name", default=os.environ.get("STRIDER_WORKER_NAME")
                        or f"strider-{os.getpid()}@{socket.gethostname()}",
                        help="worker name recorded on the jobs it runs (one live worker each)")
    parser.add_argument("--loglevel", default="INFO")
    args = parser.parse_args(argv)
    os.environ["STRIDER_WORKER_NAME"] = args.name  # recorded on the jobs this worker runs
    logging.basicConfig(level=args.loglevel, format="%(asctime)s %(levelname)s %(name)s: %(message)s")

    from storage.settings import get_settings
    from workers.registry_beat import NameTaken, RegistryBeat

    settings = get_settings()
    settings.ensure_dirs()
    beat = RegistryBeat(settings, args.name)
    try:
        beat.start()                        # "starting" from now, before the heavy imports
    except NameTaken as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, _exit_at_once)
    try:
        from storage.queue import declare_queue
        if not declare_queue(settings.broker_url, settings.queue):
            logging.getLogger("workers").warning("the broker did not answer; Celery keeps trying")
        from workers.celery_app import app
        app.worker_main(["worker", "--pool=solo", "--concurrency=1", f"--hostname={args.name}",
                         f"--loglevel={args.loglevel}", f"--queues={settings.queue}",
                         "--without-gossip", "--without-mingle", "--without-heartbeat"])
    finally:
        beat.stop()


if __name__ == "__main__":
    main()
