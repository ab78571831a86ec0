"""Our DDP next to Crocoddyl's on the swing leg of Morimoto 2003 Sec. V, in one run.

    .venv/bin/python -m pip install -e ".[bench-crocoddyl]"
    PYTHONPATH=. .venv/bin/python bench/ddp_crocoddyl.py [--repeats 7] [--threads 1 2]

The problem of ``morimoto2003_swing_leg``: N = 300 steps of 1 ms, (15°, 0°) → (−20°, 20°),
the PD servo's trajectory as x^d and its torques as the initial controls, P = 0.1 I, R = 10 I,
P_N = diag(5000, 5000, 10, 10). Crocoddyl gets the same leg as a Pinocchio model parsed from
the MJCF that ``swing_leg.mjcf`` writes (its ABA is checked against ``swing_leg.accelerations``)
and the same weights as residual costs: a running cost is dt · ½ rᵀ W r, so W = 2P/dt,
W_u = 2R/dt, and the terminal W = 2 P_N.

Two discretisations. "rk4": our ``swing_leg.step`` against ``IntegratedActionModelRK`` (four
stages); the dynamics are the same map, but Crocoddyl integrates the running cost with the
same RK4 quadrature (the cost at the four stage states) where ours takes it at x_i, so the two
optima differ a little. "euler": a semi-implicit Euler step (Crocoddyl's
``IntegratedActionModelEuler``, whose cost is dt · l(x_i, u_i)) written here on
``swing_leg.accelerations``; there the two discrete problems are the same.

Ours runs twice: with central differences of the step, and with its analytic Jacobian (whose
differences then give the second-order mode's Hessian too), as Crocoddyl uses Pinocchio's:
``swing_leg.jacobian`` on "rk4" (what ``ddp`` jobs use), ``euler_jacobian`` below on "euler".
Each solver starts from the PD torques and stops by its own test (ours: relative change of
the cost below 1e-7; Crocoddyl: Σ‖Q_u‖² below 1e-9). "solve ms" is the whole solve, setup
included (DDPProblem or solver construction, the initial rollout), median of ``--repeats``
after a warm-up that compiles Numba's kernels; ms/iter is that over the iterations. Ours
also linearises and runs one more backward pass after the last iteration (the local
policy). Threads: ``numba.set_num_threads(t)`` (Numba's pool has the machine's cores) and
``ShootingProblem.nthreads = t`` (Crocoddyl's OpenMP loop over the nodes in calc and
calcDiff); both backward passes are serial.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import tempfile
import time

import crocoddyl
import numba
import numpy as np
import pinocchio
from numba import njit

from core.ddp import DDPProblem, solve
from core.experiments import morimoto2003_swing_leg as swing
from core.models import swing_leg as leg

DT, STEPS = 0.001, 300
P, R, P_N = 0.1 * np.eye(4), 10.0 * np.eye(2), np.diag([5000.0, 5000.0, 10.0, 10.0])


@njit(cache=True, error_model="numpy")
def euler_step(x, u, w, p, dt, out):
    """Crocoddyl's Euler map: v' = v + dt θ̈, θ' = θ + dt v' (u only, no disturbance)."""
    qdd = np.empty(2)
    leg.accelerations(x, u, p, qdd)
    out[2], out[3] = x[2] + dt * qdd[0], x[3] + dt * qdd[1]
    out[0], out[1] = x[0] + dt * out[2], x[1] + dt * out[3]


@njit(cache=True, error_model="numpy")
def euler_jacobian(x, u, w, p, dt, out):
    """``euler_step``'s F_v (4, 6), analytic: v' = v + dt θ̈(x, u), θ' = θ + dt v'."""
    A, qdd = np.empty((2, 6)), np.empty(2)
    leg.rates(x, u, w, p, A, qdd)
    for r in range(2):
        for j in range(6):
            rate = (1.0 if j == 2 + r else 0.0) + dt * A[r, j]
            out[2 + r, j] = rate
            out[r, j] = (1.0 if j == r else 0.0) + dt * rate


def nominal():
    path = swing._path(np.radians([15, 0]), np.radians([-20, 20]), STEPS, DT)
    x, u = swing.run_pd(leg.params(), path, np.array([1.0, 0.5]), np.array([0.05, 0.02]), DT)
    x[-1] = [*np.radians([-20, 20]), 0, 0]
    return x, u


def pinocchio_leg(p):
    with tempfile.NamedTemporaryFile("w", suffix=".xml") as f:
        f.write(leg.mjcf(p))
        f.flush()
        return pinocchio.buildModelFromMJCF(f.name)


def aba_error(model, p, samples=1000):
    """Largest |θ̈_pinocchio − θ̈_ours| over random states and torques."""
    data, rng, ours, worst = model.createData(), np.random.default_rng(0), np.empty(2), 0.0
    for _ in range(samples):
        x, tau = rng.uniform(-1, 1, 4) * [np.pi, np.pi, 10, 10], rng.uniform(-1, 1, 2)
        leg.accelerations(x, tau, p, ours)
        worst = max(worst, np.abs(pinocchio.aba(model, data, x[:2], x[2:], tau) - ours).max())
    return worst


def crocoddyl_problem(model, x_ref, integrator):
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)

    def node(x_ref_i, w_x, w_u=None):
        costs = crocoddyl.CostModelSum(state, 2)
        costs.addCost("x", crocoddyl.CostModelResidual(
            state, crocoddyl.ActivationModelWeightedQuad(w_x),
            crocoddyl.ResidualModelState(state, x_ref_i, 2)), 1.0)
        if w_u is not None:
            costs.addCost("u", crocoddyl.CostModelResidual(
                state, crocoddyl.ActivationModelWeightedQuad(w_u),
                crocoddyl.ResidualModelControl(state, 2)), 1.0)
        dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs)
        if integrator == "rk4":
            return crocoddyl.IntegratedActionModelRK(dam, crocoddyl.RKType.four, DT)
        return crocoddyl.IntegratedActionModelEuler(dam, DT)

    running = [node(x_ref[i], 2 * np.diag(P) / DT, 2 * np.diag(R) / DT) for i in range(STEPS)]
    return crocoddyl.ShootingProblem(x_ref[0].copy(), running, node(x_ref[-1], 2 * np.diag(P_N)))


def our_cost(x, u, x_ref):
    e = x - x_ref
    return float(np.einsum("ij,jk,ik", e[:-1], P, e[:-1]) + np.einsum("ij,jk,ik", u, R, u)
                 + e[-1] @ P_N @ e[-1])


def run_ours(step, x_ref, u0, second_order, jacobian=None):
    pb = DDPProblem(step, leg.params(), DT, x_ref[0], u0, x_ref, P, R, P_N, np.zeros((0, 0)),
                    second_order=second_order, jacobian=jacobian)
    r = solve(pb)
    return r.iterations, r.costs[-1], r.x, r.u


def run_crocoddyl(problem, solver, u0):
    s = solver(problem)
    us = list(u0)
    converged = s.solve(problem.rollout(us), us, 100, True, 1e-6)  # μ0: our default
    # iter is the index of the last iteration when it returns converged
    return s.iter + converged, s.cost, np.array(s.xs), np.array(s.us)


def timed(runs, repeats):
    """Median, min and max ms of each run, interleaved so that load on the machine hits all."""
    times = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            started = time.perf_counter()
            run()
            times[name].append(1e3 * (time.perf_counter() - started))
    return {name: (statistics.median(t), min(t), max(t)) for name, t in times.items()}


def compare(model, p, x_ref, u0, integrator, step, args):
    problem = crocoddyl_problem(model, x_ref, integrator)
    x = np.array(problem.rollout(list(u0)))
    ours_x = np.empty_like(x)
    ours_x[0] = x_ref[0]
    for i in range(STEPS):
        step(ours_x[i], u0[i], np.zeros(0), p, DT, ours_x[i + 1])
    gap = np.abs(x - ours_x).max()
    if integrator == "rk4" and not gap < 1e-9:  # seen with pinocchio 4.1.0: wrong ABI
        raise SystemExit(f"Crocoddyl's RK4 rollout is off ours by {gap:.3g}: install the "
                         "pinned extra, pip install -e '.[bench-crocoddyl]'")
    print(f"\n{integrator}: initial rollouts differ by {gap:.1e}; initial cost Crocoddyl "
          f"{problem.calc(list(x), list(u0)):.6f}, ours {our_cost(ours_x, u0, x_ref):.6f}")
    runs = {"ours Gauss-Newton": lambda: run_ours(step, x_ref, u0, False),
            "ours 2nd order": lambda: run_ours(step, x_ref, u0, True),
            "Crocoddyl DDP": lambda: run_crocoddyl(problem, crocoddyl.SolverDDP, u0),
            "Crocoddyl FDDP": lambda: run_crocoddyl(problem, crocoddyl.SolverFDDP, u0)}
    analytic = leg.jacobian if integrator == "rk4" else euler_jacobian   # ours above: differences
    runs["ours GN, analytic"] = lambda: run_ours(step, x_ref, u0, False, analytic)
    runs["ours 2nd, analytic"] = lambda: run_ours(step, x_ref, u0, True, analytic)
    print(f"{'threads':>7} {'solver':>18} {'iters':>5} {'solve ms (min-max)':>22} "
          f"{'ms/iter':>8} {'final cost':>11}")
    for threads in args.threads:
        numba.set_num_threads(threads)
        problem.nthreads = threads
        out = {name: run() for name, run in runs.items()}  # warm-up (Numba compiles)
        for name, (med, low, high) in timed(runs, args.repeats).items():
            iters, cost = out[name][:2]
            print(f"{threads:>7} {name:>18} {iters:>5} {med:>9.1f} ({low:.1f}-{high:.1f}) "
                  f"{med / iters:>8.2f} {cost:>11.6f}", flush=True)
    (_, _, xc, uc), (_, _, xo, uo) = out["Crocoddyl DDP"], out["ours Gauss-Newton"]
    for name in [n for n in runs if n != "Crocoddyl DDP"]:
        print(f"max |u − u_Crocoddyl DDP| of {name}: {np.abs(out[name][3] - uc).max():.2e} "
              f"(max |u| {np.abs(uc).max():.3f} N·m)")
    print(f"each optimum in the other's cost: ours' in Crocoddyl's "
          f"{problem.calc(list(xo), list(uo)):.6f}, Crocoddyl's in ours "
          f"{our_cost(xc, uc, x_ref):.6f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    p, (x_ref, u0) = leg.params(), nominal()
    model = pinocchio_leg(p)
    print(f"machine: {platform.processor() or platform.machine()}; numpy {np.__version__}, "
          f"numba {numba.__version__}, crocoddyl {crocoddyl.__version__}, "
          f"pinocchio {pinocchio.__version__}")
    print(f"max |ABA − swing_leg.accelerations| on 1000 random states: {aba_error(model, p):.1e}")
    for integrator, step in (("rk4", leg.step), ("euler", euler_step)):
        compare(model, p, x_ref, u0, integrator, step, args)
    print(f"\nNumba threading layer: {numba.threading_layer()}")


if __name__ == "__main__":
    main()
