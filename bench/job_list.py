"""What one poll of the job list costs as the table grows: ``GET /v1/jobs`` in full against
``view=summary`` (the dashboard's poll, every second), unfiltered and filtered, side by side
on one service.

    PYTHONPATH=. .venv/bin/python bench/job_list.py [--jobs 1000] [--big-every 10]

Fills a fresh SQLite database with ``--jobs`` succeeded jobs, every ``--big-every``-th one an
experiment with a ~100 kB result and 20 artifacts (a recipe's job), the rest small dp jobs
with 4 artifacts; starts the API on it (no workers) and times each request (median of 9).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from datetime import timedelta
from pathlib import Path

import httpx

from storage.db import session_for
from storage.migrate import upgrade
from storage.models import Artifact, Job, utcnow

ROOT = Path(__file__).resolve().parent.parent
BIG_RESULT = {"gaits": {f"G{i}": {"curve": list(range(2000))} for i in range(10)}}


def fill(url: str, n: int, big_every: int) -> None:
    upgrade(url)
    now = utcnow()
    with session_for(url) as session:
        for i in range(n):
            big = i % big_every == 0
            job = Job(id=str(uuid.uuid4()), kind="experiment" if big else "dp",
                      spec={"kind": "dp", "model": "linear"}, spec_hash="h", status="succeeded",
                      result=BIG_RESULT if big else {"converged": True}, attempts=1, retries=0,
                      created_at=now - timedelta(seconds=i))
            session.add(job)
            for k in range(20 if big else 4):
                session.add(Artifact(job_id=job.id, name=f"a{k}", path=f"{job.id}/a{k}.zarr",
                                     shape=[10, 10], dtype="float64", nbytes=800, attrs={},
                                     axes=[{"name": "x", "unit": "", "divisions": 10}]))
        session.commit()


def timed(http: httpx.Client, params: dict) -> tuple[float, int]:
    samples, size = [], 0
    for _ in range(9):
        began = time.perf_counter()
        response = http.get("/v1/jobs", params=params)
        samples.append(time.perf_counter() - began)
        size = len(response.content)
    return statistics.median(samples) * 1e3, size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=1000)
    parser.add_argument("--big-every", type=int, default=10)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as data:
        fill(f"sqlite:///{data}/strider.sqlite", args.jobs, args.big_every)
        port = 8900 + os.getpid() % 90
        env = {**os.environ, "STRIDER_DATA_DIR": data, "STRIDER_PORT": str(port)}
        api = subprocess.Popen([sys.executable, "-m", "api.serve", "--workers", "0",
                                "--log-level", "warning"], cwd=ROOT, env=env)
        try:
            with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=60) as http:
                deadline = time.monotonic() + 60
                while time.monotonic() < deadline:
                    try:
                        if http.get("/v1/health").status_code == 200:
                            break
                    except httpx.HTTPError:
                        time.sleep(0.2)
                print(f"{args.jobs} jobs, every {args.big_every}th with a ~100 kB result")
                for label, extra in (("newest 100", {}), ("status=succeeded", {"status": "succeeded"}),
                                     ("kind=dp", {"kind": "dp"})):
                    full_ms, full_b = timed(http, extra)
                    summary_ms, summary_b = timed(http, {**extra, "view": "summary"})
                    print(f"{label:18s} full {full_ms:7.1f} ms {full_b / 1e3:8.1f} kB   summary "
                          f"{summary_ms:6.1f} ms {summary_b / 1e3:6.1f} kB   ratio "
                          f"{full_ms / summary_ms:5.1f}× time, {full_b / summary_b:5.1f}× bytes")
        finally:
            api.terminate()
            api.wait(timeout=20)


if __name__ == "__main__":
    main()
