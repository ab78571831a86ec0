"""Milliseconds per DDP and minimax-DDP iteration: the swing leg (N = 300) and the five-link
half cycle of ``morimoto2003`` (N = 175 at 2 ms), with the derivatives' share apart.

    PYTHONPATH=. .venv/bin/python bench/ddp_iteration.py [--iterations 10]

Each design runs once to compile and warm up, then ``--iterations`` iterations are timed.
"""

from __future__ import annotations

import argparse
import platform

import numba
import numpy as np

from core.experiments import get_experiment
from core.experiments import morimoto2003 as walking
from core.experiments import morimoto2003_swing_leg as swing
from core.models import five_link
from core.models import swing_leg as leg


def swing_designs(iterations: int):
    v = get_experiment("morimoto2003_swing_leg").validate({"max_iterations": iterations})
    path = swing._path(np.radians([15, 0]), np.radians([-20, 20]), 300, 0.001)
    x, u = swing.run_pd(leg.params(), path, np.array([1.0, 0.5]), np.array([0.05, 0.02]), 0.001)
    x[-1] = [*np.radians([-20, 20]), 0, 0]
    return lambda second, minimax: swing.design({**v, "second_order": second}, x, u, minimax)


def walking_designs(iterations: int):
    v = get_experiment("morimoto2003").validate({"max_iterations": iterations})
    p = five_link.params()
    x, u, _ = walking.nominal(v, p)
    return lambda second, minimax: walking.design({**v, "second_order": second}, p, x, u, minimax)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=10)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"{numba.get_num_threads()} Numba threads")
    print(f"{'problem':>10} {'method':>8} {'Q model':>12} {'N':>4} {'ms/iter':>8} "
          f"{'derivatives':>12} {'backward':>9} {'forward':>8}")
    for name, make in (("swing leg", swing_designs), ("five-link", walking_designs)):
        design = make(args.iterations)
        for minimax in (False, True):
            for second in (1, 0):
                design(second, minimax)  # compile and warm up
                r = design(second, minimax)
                per = 1e3 / max(r.iterations, 1)
                t = r.timings
                print(f"{name:>10} {'minimax' if minimax else 'ddp':>8} "
                      f"{'2nd order' if second else 'Gauss-Newton':>12} {len(r.u):>4} "
                      f"{per * r.wall_s:>8.1f} {per * t['derivatives_s']:>12.1f} "
                      f"{per * t['backward_s']:>9.1f} {per * t['forward_s']:>8.1f}", flush=True)


if __name__ == "__main__":
    main()
