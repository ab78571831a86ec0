"""DP sweep throughput: Numba kernels against the vectorised NumPy sweep, side by side.

    .venv/bin/python bench/dp_sweep.py [--quick]

Prints state-action backups per second for each implementation on the same
problem in the same run, and the ratio to NumPy. Absolute times depend on the
machine; the ratios are the figures to compare.
"""

from __future__ import annotations

import argparse
import platform
import time

import numba
import numpy as np

from core.dp import numpy_reference
from core.dp.problem import ActionSet, DiscountedCost, DPProblem, MinTimeCost
from core.dp.solver import solve, uses_cache, warm_up
from core.grid import Grid
from core.models import get_model


def pendulum(n: int) -> DPProblem:
    return DPProblem(get_model("pendulum").resolve({}),
                     Grid.create([-np.pi, -12], [np.pi, 12], [n, n], [True, False]),
                     ActionSet((-1.8,), (1.8,), (21,)), DiscountedCost(0.99), dt=0.02)


def linear4(n: int) -> DPProblem:
    a = [[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]
    b = [[0, 0], [1, 0], [0, 0], [0, 1]]
    return DPProblem(get_model("linear").resolve({"A": a, "B": b}),
                     Grid.create([-1] * 4, [1] * 4, [n] * 4), ActionSet((-1, -1), (1, 1), (3, 3)),
                     MinTimeCost((-0.1,) * 4, (0.1,) * 4), dt=0.05)


def with_actions(problem: DPProblem, **kw) -> DPProblem:
    fields = {f: getattr(problem, f) for f in ("model", "grid", "actions", "cost", "dt")}
    return DPProblem(**fields, **kw)


def numba_rate(problem: DPProblem, sweeps: int) -> tuple[float, float]:
    """(backups/s over the sweeps, seconds spent caching f̂ beforehand)."""
    times = []
    solve(with_actions(problem, max_iterations=sweeps, tolerance=1e-30,
                       cache_transitions=problem.cache_transitions),
          progress=lambda p: times.append(p.elapsed_s))
    sweep_s = (times[-1] - times[0]) / (len(times) - 1)
    setup_s = times[0] - sweep_s
    return problem.grid.size * problem.actions.candidates_per_state / sweep_s, setup_s


def numpy_rate(problem: DPProblem, sweeps: int) -> float:
    value = np.random.default_rng(0).uniform(0, 1, problem.grid.size)
    if problem.actions.samples:
        rng = np.random.default_rng(1)
        k = problem.actions.candidates_per_state
        candidates = rng.uniform(problem.actions.lower, problem.actions.upper,
                                 (problem.grid.size, k, problem.actions.dim))
    else:
        candidates = problem.actions.table()
    started = time.perf_counter()
    for _ in range(sweeps):
        value, _, _ = numpy_reference.sweep(problem, value, candidates)
    elapsed = (time.perf_counter() - started) / sweeps
    return problem.grid.size * problem.actions.candidates_per_state / elapsed


def cases(quick: bool):
    n2, n4 = (101, 13) if quick else (201, 21)
    p, l4 = pendulum(n2), linear4(n4)
    for name, base in ((f"pendulum {n2}x{n2}, 21 torques", p),
                       (f"linear 4-D {n4}^4, 9 actions", l4)):
        yield name, "exhaustive, cached f̂", with_actions(base, cache_transitions=True)
        yield name, "exhaustive, f̂ on the fly", with_actions(base, cache_transitions=False)
        sampled = ActionSet(base.actions.lower, base.actions.upper, samples=4, seed=0)
        yield name, "random, 4 samples + held", DPProblem(base.model, base.grid, sampled,
                                                          base.cost, dt=base.dt)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller grids")
    parser.add_argument("--sweeps", type=int, default=20)
    args = parser.parse_args()
    warm_up()
    print(f"machine: {platform.processor() or platform.machine()}, {numba.get_num_threads()} Numba "
          f"threads, numpy {np.__version__}, numba {numba.__version__}")
    print("| problem | mode | Numba backups/s | NumPy backups/s | ratio | f̂ caching s |")
    print("|---|---|---:|---:|---:|---:|")
    for name, mode, problem in cases(args.quick):
        fast, setup = numba_rate(problem, args.sweeps)
        slow = numpy_rate(problem, max(1, args.sweeps // 10))
        caching = f"{setup:.2f}" if uses_cache(problem) else "—"
        print(f"| {name} | {mode} | {fast / 1e6:.1f} M | {slow / 1e6:.2f} M | {fast / slow:.0f}x | "
              f"{caching} |", flush=True)


if __name__ == "__main__":
    main()
