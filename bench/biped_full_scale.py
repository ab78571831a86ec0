"""The full Table 3.1 continuous-time biped DP (≈9.3 M states), timed to convergence.

    PYTHONPATH=. .venv/bin/python bench/biped_full_scale.py [--target running|walking]
        [--log FILE] [--out FILE]

Prints one line per round (rounds, mean change, elapsed) and finally a JSON summary with
the wall time, rounds, samples per second, basin sizes per phase and the peak resident
memory of the process. Long: about an hour on a 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import numba

from core.biped import RUNNING, WALKING, BipedProblem, solve, table_3_1_grids
from core.models import smm


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", choices=("running", "walking"), default="running")
    ap.add_argument("--max-rounds", type=int, default=1500)
    ap.add_argument("--out", help="write the JSON summary here as well")
    args = ap.parse_args()
    target = RUNNING if args.target == "running" else WALKING
    problem = BipedProblem(smm.params(), table_3_1_grids(), target, max_rounds=args.max_rounds)
    print(f"states per phase {problem.sizes}, total {problem.size:,}; "
          f"tables {problem.table_bytes() / 2**20:.0f} MiB", flush=True)

    def progress(p) -> None:
        print(f"round {p.iteration:4d}  mean change {p.residual:.3e}  {p.elapsed_s:8.1f} s",
              flush=True)

    started = time.perf_counter()
    result = solve(problem, progress=progress)
    summary = {
        "target": args.target, "states": problem.size, "states_per_phase": list(problem.sizes),
        "rounds": result.rounds, "converged": result.converged,
        "mean_change": result.mean_change, "tolerance": problem.tolerance,
        "wall_s": round(time.perf_counter() - started, 1), "solve_s": round(result.wall_s, 1),
        "samples": result.samples, "samples_per_s": round(result.samples_per_s),
        "basin_per_phase": result.basin_sizes(),
        "peak_rss_mib": round(result.peak_rss_bytes / 2**20, 1),
        "table_mib": round(problem.table_bytes() / 2**20, 1),
        "threads": numba.get_num_threads(), "machine": platform.processor() or platform.machine(),
        "python": sys.version.split()[0],
    }
    print(json.dumps(summary, indent=2))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(summary, f, indent=2)


if __name__ == "__main__":
    main()
