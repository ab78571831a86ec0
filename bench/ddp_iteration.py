"""Milliseconds per DDP and minimax-DDP iteration, Numba against the plain-NumPy iteration of
``core/ddp/numpy_reference.py`` on the same problems, with the derivatives' share apart.

    PYTHONPATH=. .venv/bin/python bench/ddp_iteration.py [--iterations 8]

Both sides linearise by central differences, so that they run the same iteration (``ddp``
jobs use the models' analytic Jacobians; docs/benchmarks.md times those apart).
Problems: the swing leg of ``morimoto2003_swing_leg`` (N = 300, 1 ms) and the five-link half
cycle of ``morimoto2003`` (a settled PD step, N = 175 at 2 ms) with a quadratic terminal cost
on the nominal's end (the NumPy reference has no feature term or periodic penalty). Numba
runs once to compile, then ``--iterations`` iterations are timed; NumPy runs one iteration
(one backward pass and the full-step forward pass).
"""

from __future__ import annotations

import argparse
import platform
import time

import numba
import numpy as np

from core.ddp import DDPProblem, numpy_reference, solve
from core.experiments import get_experiment
from core.experiments import morimoto2003 as walking
from core.experiments import morimoto2003_swing_leg as swing
from core.models import five_link
from core.models import swing_leg as leg


def swing_problem(second: int, minimax: bool, iterations: int):
    path = swing._path(np.radians([15, 0]), np.radians([-20, 20]), 300, 0.001)
    x, u = swing.run_pd(leg.params(), path, np.array([1.0, 0.5]), np.array([0.05, 0.02]), 0.001)
    x[-1] = [*np.radians([-20, 20]), 0, 0]
    G = 20 * np.eye(2) if minimax else np.zeros((0, 0))
    return DDPProblem(leg.step, leg.params(), 0.001, x[0], u, x, 0.1 * np.eye(4), 10 * np.eye(2),
                      np.diag([5000.0, 5000.0, 10.0, 10.0]), G, second_order=bool(second),
                      max_iterations=iterations, raise_G=minimax), numpy_reference.swing_leg_step


def walking_problem(second: int, minimax: bool, iterations: int):
    v = get_experiment("morimoto2003").validate({})
    p = five_link.params()
    x, u, _ = walking.nominal(v, p)
    G = np.diag([v["G_ankle"]] + [v["G_joint"]] * 4) if minimax else np.zeros((0, 0))
    PN = np.diag([1e4] * 5 + [10.0, 10.0, 10.0, 5.0, 5.0])
    return DDPProblem(five_link.step, p, v["dt"], x[0], u, x, 0.25 * np.eye(10), 3 * np.eye(4),
                      PN, G, second_order=bool(second), max_iterations=iterations,
                      raise_G=minimax and bool(v["raise_G"])), \
        numpy_reference.five_link_step


def numpy_iteration_s(pb: DDPProblem, step) -> float:
    x, u = np.empty((pb.steps + 1, len(pb.x0))), pb.u_init
    w = np.zeros((pb.steps, pb.G.shape[0]))
    x[0] = pb.x0
    for i in range(pb.steps):
        x[i + 1] = step(x[i], u[i], w[i], pb.params, pb.dt)
    started = time.perf_counter()
    k, gains, _, _ = numpy_reference.backward(step, pb, x, u, w, mu=1e-6)
    numpy_reference.forward(step, pb, x, u, w, k, gains, 1.0)
    return time.perf_counter() - started


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=8)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"{numba.get_num_threads()} Numba threads")
    print(f"{'problem':>10} {'method':>8} {'Q model':>12} {'N':>4} {'ms/iter':>8} "
          f"{'derivatives':>12} {'backward':>9} {'forward':>8} {'NumPy ms':>9} {'ratio':>6}")
    for name, make in (("swing leg", swing_problem), ("five-link", walking_problem)):
        for minimax in (False, True):
            for second in (1, 0):
                pb, step = make(second, minimax, args.iterations)
                solve(pb)  # compile and warm up
                r = solve(pb)
                per = 1e3 / max(r.iterations, 1)
                t = r.timings
                ms = per * r.wall_s
                ref = 1e3 * numpy_iteration_s(pb, step)
                print(f"{name:>10} {'minimax' if minimax else 'ddp':>8} "
                      f"{'2nd order' if second else 'Gauss-Newton':>12} {pb.steps:>4} "
                      f"{ms:>8.1f} {per * t['derivatives_s']:>12.1f} {per * t['backward_s']:>9.1f} "
                      f"{per * t['forward_s']:>8.1f} {ref:>9.0f} {ref / ms:>6.0f}", flush=True)


if __name__ == "__main__":
    main()
