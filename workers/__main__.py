"""``python -m workers``: start one worker process on the configured broker and queue."""

from __future__ import annotations

import argparse
import logging
import os
import socket


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="strider worker", description=__doc__)
    parser.add_argument("--name", default=os.environ.get("STRIDER_WORKER_NAME")
                        or f"strider-{os.getpid()}@{socket.gethostname()}",
                        help="worker name recorded on the jobs it runs")
    parser.add_argument("--loglevel", default="INFO")
    args = parser.parse_args(argv)
    os.environ["STRIDER_WORKER_NAME"] = args.name  # recorded on the jobs this worker runs
    logging.basicConfig(level=args.loglevel, format="%(asctime)s %(levelname)s %(name)s: %(message)s")

    from storage.settings import get_settings
    from workers.celery_app import app

    settings = get_settings()
    settings.ensure_dirs()
    app.worker_main(["worker", "--pool=solo", "--concurrency=1", f"--hostname={args.name}",
                     f"--loglevel={args.loglevel}", f"--queues={settings.queue}",
                     "--without-gossip", "--without-mingle", "--without-heartbeat"])


if __name__ == "__main__":
    main()
