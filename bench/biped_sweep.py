"""Biped DP throughput for growing grids: the Numba improvement sweep against the plain
NumPy/SciPy backup of the same nodes, side by side, and time to convergence.

    PYTHONPATH=. .venv/bin/python bench/biped_sweep.py [--grids NAME ...] [--converge N]

For each grid (coarse to Table 3.1 scale) prints the states, seconds per improvement sweep and
per evaluation sweep, simulated samples per second for Numba and for the NumPy reference
(timed on a random subset of the same grid's nodes), their ratio, and with ``--converge N``
the rounds and seconds to convergence for the first N grids.
"""

from __future__ import annotations

import argparse
import platform
import time

import numba
import numpy as np

from core.biped import RUNNING, BipedProblem, solve, table_3_1_grids
from core.biped.numpy_reference import Reference
from core.biped.solver import initial_tables, samples_per_round
from core.models import smm

# (flight z, α, l, d) divisions; ẋ and ż keep Table 3.1's 26 and 21
GRIDS = {"coarse": (7, 11, 5, 8), "medium": (16, 26, 11, 15), "fine": (21, 36, 15, 25),
         "table 3.1": (31, 51, 21, 36)}
REFERENCE_NODES = 200


def problem_for(divisions, **kw) -> BipedProblem:
    fz, a, l, d = divisions
    return BipedProblem(smm.params(), table_3_1_grids(flight_z=(0.6, 1.2, fz),
                                                      alpha_deg=(40.0, 140.0, a),
                                                      leg=(0.8, 1.0, l), step=(0.25, 1.30, d)),
                        RUNNING, **kw)


def samples_per_node(problem: BipedProblem) -> float:
    return samples_per_round(problem) / problem.size


def numba_timing(problem: BipedProblem, rounds: int = 3) -> tuple[float, float]:
    """(s per improvement sweep, s per evaluation sweep), after a warm-up round."""
    times = {}
    for evaluations in (0, problem.evaluation_sweeps):
        p = BipedProblem(**{**problem.__dict__, "evaluation_sweeps": evaluations,
                            "max_rounds": rounds + 1, "tolerance": 1e-30})
        stamps = []
        solve(p, progress=lambda s: stamps.append(s.elapsed_s))
        times[evaluations] = (stamps[-1] - stamps[0]) / rounds
    improve = times[0]
    return improve, (times[problem.evaluation_sweeps] - improve) / problem.evaluation_sweeps


def numpy_rate(problem: BipedProblem) -> float:
    """Simulated samples per second of the NumPy reference's backup on random nodes."""
    target = problem.target_mask()
    value, policy = initial_tables(problem, target)
    value = np.where(target == 1, 0.0, np.random.default_rng(0).uniform(0.3, 1.0, problem.size))
    ref = Reference(problem, value.astype(np.float32), policy)
    nodes = np.random.default_rng(1).choice(np.flatnonzero(target == 0), REFERENCE_NODES,
                                            replace=False)
    started = time.perf_counter()
    for g in nodes:
        ref.improve(int(g), 0)
    per_node = (time.perf_counter() - started) / len(nodes)
    return samples_per_node(problem) / per_node


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grids", nargs="*", default=list(GRIDS), choices=list(GRIDS))
    ap.add_argument("--converge", type=int, default=0,
                    help="also solve the first N grids to convergence")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"{numba.get_num_threads()} Numba threads")
    print(f"{'grid':>10} {'states':>10} {'improve s':>10} {'eval s':>8} {'numba samples/s':>16} "
          f"{'numpy samples/s':>16} {'ratio':>7} {'rounds':>7} {'converge s':>10}")
    for k, name in enumerate(args.grids):
        problem = problem_for(GRIDS[name])
        improve_s, eval_s = numba_timing(problem, rounds=2 if problem.size > 5e6 else 3)
        numba_rate = samples_per_node(problem) * problem.size / improve_s
        ref_rate = numpy_rate(problem)
        rounds = seconds = ""
        if k < args.converge:
            result = solve(problem)
            rounds, seconds = str(result.rounds), f"{result.wall_s:.0f}"
        print(f"{name:>10} {problem.size:>10,} {improve_s:>10.2f} {eval_s:>8.3f} "
              f"{numba_rate:>16,.0f} {ref_rate:>16,.0f} {numba_rate / ref_rate:>7.0f} "
              f"{rounds:>7} {seconds:>10}", flush=True)


if __name__ == "__main__":
    main()
