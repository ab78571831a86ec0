"""PI²-WG on RABBIT: rollouts per second of the Numba walk against a plain-NumPy step of the
same closed loop (``core/pi2/numpy_reference.py``) in the same run, and the wall time of a
full learning.

    PYTHONPATH=. .venv/bin/python bench/pi2_rollouts.py [--updates 1500] [--threads 1]

A rollout is N = 300 samples of δt = 0.01 s (3 s of walking) from Appendix A's x0 with the
eq. (A.1) gait elevated to degree 6, in the learning phase (no saturation, ideal friction).
The Numba figure is whole walks (strikes, records and the zero-dynamics table included);
the NumPy one is only the 300 RK4 steps of the held-torque closed loop, timed over
``--numpy-steps`` steps and scaled. ``--updates`` then runs the flat scenario's learning
(0 skips it) with ``--threads`` Numba threads.
"""

from __future__ import annotations

import argparse
import platform
import time

import numba
import numpy as np
from numba import njit

from core.models.rabbit import hzd
from core.models.rabbit import walk as W
from core.models.rabbit.dynamics import (DYN_WORK, T_QDD, _accelerations, _contact_force,
                                         _point_state, com_lever, hip_lever, link_trig)
from core.pi2 import numpy_reference as R
from core.pi2 import scenarios as S
from core.pi2.learning import (HIP_MIN, Settings, Walks, learn, make_ctrl, make_ctrls,
                               plant_params)


def numba_rollouts_per_s(settings: Settings, thetas: np.ndarray, x0: np.ndarray,
                         repeats: int) -> tuple[float, float]:
    """(rollouts/s, mean samples walked) of K walks from x0 in one batch, best of ``repeats``."""
    p = plant_params(settings)
    ctrls = make_ctrls(make_ctrl(settings, thetas[0]), thetas)
    best = np.inf
    for _ in range(repeats + 1):            # the first run compiles
        w = Walks.empty(len(ctrls), settings.steps, 20)
        t = time.perf_counter()
        W.walk_batch(x0, ctrls, p, settings.dt, settings.impact_dt, np.inf, HIP_MIN,
                     20, w.states, w.samples, w.impacts, w.done)
        best = min(best, time.perf_counter() - t)
    return len(ctrls) / best, float(w.done[:, 0].mean())


# Each loop nudges its input, so that the compiler cannot hoist the call out of the loop.
@njit
def _controller_loop(x, ctrl, n):
    u, qdd, work = np.empty(4), np.empty(5), np.empty(hzd.WORK)
    total = 0.0
    for _ in range(n):
        x[0] += 1e-12
        hzd.control(x, ctrl, u, qdd, work)
        total += qdd[0]
    return total


@njit
def _plant_loop(x, p, n):
    u, work = np.ones(4), np.empty(DYN_WORK)
    total = 0.0
    for _ in range(n):
        x[0] += 1e-12
        _accelerations(x, u, p, work, 0)
        total += work[T_QDD]
    return total


@njit
def _sample_extras_loop(x, p, n):
    """The walk's per-sample contact force and hip, from the controller's sines and cosines."""
    qdd = np.ones(5)
    com, lever = np.empty(5), np.empty(5)
    com_lever(p, com)
    hip_lever(p, lever)
    trig = np.empty(15)
    link_trig(x, trig, 0)
    total = 0.0
    for _ in range(n):
        qdd[0] += 1e-12
        x[5] += 1e-12
        ft, fn = _contact_force(trig, 0, qdd, com, p)
        total += ft + _point_state(x, trig, 0, lever)[0]
    return total


def parts_us(settings: Settings, theta: np.ndarray, n: int = 200_000) -> dict:
    """Microseconds per call of what a walk's sample costs: one controller evaluation, one
    plant evaluation (three per sample, for the RK4 stages) and the sample's contact force and
    hip height; best of three."""
    p, x = plant_params(settings), S.INITIAL_STATE.copy()
    ctrl = make_ctrl(settings, theta)
    out = {}
    for name, loop, args in (("controller", _controller_loop, (x.copy(), ctrl)),
                             ("plant", _plant_loop, (x.copy(), p)),
                             ("contact force and hip", _sample_extras_loop, (x.copy(), p))):
        loop(*args, 10)
        best = np.inf
        for _ in range(3):
            t = time.perf_counter()
            loop(*args, n)
            best = min(best, (time.perf_counter() - t) / n)
        out[name] = 1e6 * best
    return out


def numpy_rollouts_per_s(settings: Settings, theta: np.ndarray, steps: int) -> float:
    """300-sample rollouts per second of the NumPy closed loop (torques held over each δt)."""
    p = plant_params(settings)
    x = S.INITIAL_STATE.copy()
    t = time.perf_counter()
    for _ in range(steps):
        u = R.torques(x, theta, S.Z_PLUS, S.Z_MINUS, p)
        x = R.rk4_held(x, u, settings.dt, p)
    per_step = (time.perf_counter() - t) / steps
    return 1.0 / (per_step * settings.steps)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=1500)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--numpy-steps", type=int, default=20)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    settings = Settings(scenario="flat")
    theta = settings.initial_theta()
    rng = np.random.default_rng(0)
    thetas = theta[None] + rng.normal(0, 0.01, (10,) + theta.shape)
    print(f"machine: {platform.processor() or platform.machine()}, {numba.get_num_threads()} "
          f"Numba thread(s)")
    fast, walked = numba_rollouts_per_s(settings, thetas, S.INITIAL_STATE, 5)
    slow = numpy_rollouts_per_s(settings, theta, args.numpy_steps)
    print("µs per call: " + ", ".join(f"{k} {v:.2f}" for k, v in parts_us(settings, theta).items()))
    print(f"Numba walks of eq. (A.1)'s gait, perturbed: {fast:9.0f} rollouts/s (on average "
          f"{walked:.0f} of {settings.steps} samples walked)")
    # a gait that walks the whole 3 s: the learned one, from its own start
    if args.updates:
        result = learn(Settings(scenario="flat", updates=2))   # compile outside the timing
        t = time.perf_counter()
        result = learn(Settings(scenario="flat", updates=args.updates))
        wall = time.perf_counter() - t
        gait = result.thetas[-1][None] + rng.normal(0, 1e-4, (10,) + theta.shape)
        full, walked = numba_rollouts_per_s(settings, gait, result.x0, 5)
        print(f"Numba walks of the learned gait: {full:9.0f} rollouts/s ({walked:.0f} samples)")
        print(f"NumPy closed loop: {slow:9.2f} rollouts/s of {settings.steps} samples "
              f"(ratio {full / slow:.0f}x)")
        print(f"learning, flat scenario, {args.updates} updates of {settings.rollouts} rollouts: "
              f"{wall:.1f} s ({args.updates * (settings.rollouts + 1) / wall:.0f} rollouts/s)")
    else:
        print(f"NumPy closed loop: {slow:9.2f} rollouts/s (ratio {fast / slow:.0f}x)")


if __name__ == "__main__":
    main()
