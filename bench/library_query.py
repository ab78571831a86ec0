"""Nearest-neighbour lookup latency of a motion library (thesis Ch. 6: a lookup at every gait
event of a 1 kHz loop, which the thesis had to run at 250 Hz).

    PYTHONPATH=. .venv/bin/python bench/library_query.py [--url URL --job ID]

Times ``LibraryIndex.nearest`` in process on the default library grid (30,300 flight-apex and
single-support-apex starts); with a service address and a finished library job, also the
HTTP round trip of ``GET /v1/jobs/{id}/library/nearest`` (with and without the rows).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from core.biped.library import LibraryIndex
from core.experiments import get_experiment
from core.experiments.martin2019_motion_library import starts


def percentiles(samples_s: list[float]) -> str:
    us = np.array(samples_s) * 1e6
    return f"median {np.median(us):8.1f} µs   p99 {np.percentile(us, 99):8.1f} µs"


def in_process(queries: np.ndarray) -> None:
    v = get_experiment("martin2019_motion_library").validate({"job": "bench"})
    grid = starts(v)
    index = LibraryIndex(grid)
    phases = grid[np.random.default_rng(0).integers(0, len(grid), len(queries)), 0].astype(int)
    times = []
    for q, phase in zip(queries, phases):
        began = time.perf_counter()
        index.nearest(q, phase)
        times.append(time.perf_counter() - began)
    print(f"in process, {len(grid):,} starts:  {percentiles(times)}")


def over_http(url: str, job: str, queries: np.ndarray) -> None:
    import httpx

    with httpx.Client(base_url=url) as http:
        for rows in ("false", "true"):
            times = []
            for q in queries:
                began = time.perf_counter()
                r = http.get(f"/v1/jobs/{job}/library/nearest",
                             params={"state": ",".join(map(str, q)), "rows": rows})
                r.raise_for_status()
                times.append(time.perf_counter() - began)
            print(f"HTTP, rows={rows:5}:            {percentiles(times)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url")
    ap.add_argument("--job")
    ap.add_argument("--queries", type=int, default=2000)
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    queries = np.column_stack([rng.uniform(0.85, 1.15, args.queries),
                               rng.uniform(0.0, 4.0, args.queries),
                               rng.uniform(-0.2, 0.2, args.queries)])
    in_process(queries)
    if args.url and args.job:
        over_http(args.url, args.job, queries[:500])


if __name__ == "__main__":
    main()
