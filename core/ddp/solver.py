"""DDP and minimax-DDP iterations (Morimoto et al. Sec. II-B): backward pass, then forward
passes with a backtracking line search, with Levenberg–Marquardt regularisation.

A step of length α is accepted when the cost moves the way the quadratic model predicts,
(J_new − J) / (α ΔV1 + α² ΔV2) > ``ACCEPT``; for standard DDP that is a decrease, for minimax
DDP the saddle objective may move either way as u descends and w ascends.

The regularisation μ is added to Q_uu; for minimax, μ is subtracted from Q_ww only after the
saddle test has passed without it. Damping the controls still changes V_xx, which can let the
iterations pass where the game has no saddle, or end where Q_uu of the second-order model is
indefinite, so every design is checked at the end by a pass about its final trajectory with no
regularisation (``STOP_NO_MINIMUM``, ``STOP_NO_SADDLE`` where it fails), and a minimax w must
do at least as well for the maximiser as no disturbance against the same control policy
(``STOP_NOT_BEST``: raising G where w is already large can leave a local saddle at which w
cancels u).

With ``raise_G`` a minimax backward pass raises the disturbance weight of the steps where the
game has no saddle, or a barely concave one, until Q_ww ≤ −λ_min(G) I there (``kernels``); the
weights only grow, and the objective is re-evaluated with them before the line search.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from core.ddp import kernels
from core.ddp.problem import DDPProblem
from core.models.base import counted

ALPHAS = tuple(0.5 ** k for k in range(10))
ACCEPT = 0.1
MU_MIN, MU_MAX, MU_FACTOR = 1e-8, 1e10, 10.0
STOP_CONVERGED = "converged"
STOP_ITERATIONS = "max_iterations"
STOP_BACKWARD = (f"the backward pass failed at the largest regularisation (mu = {MU_MAX:g}): "
                 "{cause}; the trajectory is the last accepted one")
STOP_NO_SADDLE = ("no saddle along the final trajectory: without regularisation the saddle "
                  "test fails at step {step} (Q_ww not negative definite for the weights G_i, "
                  "or Q_uu − Q_uw Q_ww⁻¹ Q_wu not positive definite), so this is no minimax "
                  "solution (the iterations' damping hid it){remedy}")
GAUSS_NEWTON = ("; the Gauss-Newton model (second_order false) drops the dynamics' second "
                "derivatives, which can make Q_uu or V_xx indefinite beyond any regularisation")
STOP_NO_POLICY = ("; no backward pass about it succeeds, so it has no local policy: its gains and "
                  "value are NaN")
STOP_NO_MINIMUM = ("no local minimum along the final trajectory: without regularisation Q_uu is "
                   "not positive definite at step {step}, so the cost can still fall there along a "
                   "direction of u that the iterations' damping hid{remedy}")
STOP_NOT_BEST = ("no saddle: the design's control policy run with no disturbance costs {none:.6g}, "
                 "more than the design's objective {cost:.6g}, so its w is not the maximiser's "
                 "best answer to it (w = 0 does better), only a local one; u and w work "
                 "against each other here")
STOP_LINE_SEARCH = (f"no line-search step improved the cost at the largest regularisation "
                    f"(mu = {MU_MAX:g}); the trajectory is the last accepted one")


@dataclass
class DDPResult:
    """The optimised trajectory and its local policy u = u_opt + K (x − x_opt) (eq. 2).

    ``gains`` (N, m, n) is the control part of the joint gain; ``disturbance_gains`` (N, k, n)
    the disturbance's. ``value`` holds V_x and V_xx along the trajectory (N + 1 rows).
    ``disturbance_weights`` (N, k, k) are the G_i of the design, G + ``weight_raise``[i] I:
    G, raised where ``raise_G`` needed it.
    """

    x: np.ndarray
    u: np.ndarray
    w: np.ndarray
    gains: np.ndarray
    disturbance_gains: np.ndarray
    feedforward: np.ndarray
    value_x: np.ndarray
    value_xx: np.ndarray
    costs: list[float]
    converged: bool
    iterations: int
    wall_s: float
    disturbance_weights: np.ndarray
    weight_raise: np.ndarray
    timings: dict = field(default_factory=dict)
    stop: str = ""          # why the iterations ended: one of the STOP_* above

    def policy(self, i: int, x: np.ndarray) -> np.ndarray:
        return self.u[i] + self.gains[i] @ (np.asarray(x) - self.x[i])

    def raise_summary(self) -> dict:
        """How many steps had G raised, and by how much (median and largest ν_i of those)."""
        raised = self.weight_raise[self.weight_raise > 0]
        return {"G_raised_steps": int(raised.size),
                "G_raise_median": float(np.median(raised)) if raised.size else 0.0,
                "G_raise_max": float(raised.max()) if raised.size else 0.0}


def _arrays(pb: DDPProblem):
    n, m, k = pb.x0.shape[0], pb.u_init.shape[1], pb.G.shape[0]
    steps = pb.steps
    return (np.zeros((steps, m + k)), np.zeros((steps, m + k, n)), np.zeros((steps + 1, n)),
            np.zeros((steps + 1, n, n)), np.zeros((steps, n, n + m + k)))


def _weights(pb: DDPProblem) -> np.ndarray:
    """G_i (N, k, k): G at every step, before any raise."""
    return np.ascontiguousarray(np.repeat(pb.G[None], pb.steps, axis=0))


def _rollout(pb: DDPProblem, x0, u, w, gs, x_ref=None, gains=None):
    """The trajectory and objective (weights ``gs``) of the controls z = (u, w) + K (x − x_ref),
    open loop when ``gains`` is None."""
    n, steps, nz = pb.x0.shape[0], pb.steps, u.shape[1] + w.shape[1]
    x = np.zeros((steps + 1, n))
    running = kernels.forward(*pb.compiled, pb.params, pb.dt, pb.correction, x0,
                              np.zeros((steps + 1, n)) if x_ref is None else x_ref, u, w,
                              np.zeros((steps, nz)),
                              np.zeros((steps, nz, n)) if gains is None else gains, 0.0,
                              pb.x_ref, pb.P, pb.R, gs, pb.S, pb.feature_ref, x,
                              np.empty_like(u), np.empty_like(w))
    if not np.isfinite(running):                     # it stopped at the first non-finite state
        return x, np.inf
    return x, running + pb.boundary_terms(x0, x[-1])[0]


def first_non_finite(x: np.ndarray) -> int | None:
    """The first row (step) of a trajectory with a non-finite entry, or None."""
    bad = np.flatnonzero(~np.all(np.isfinite(x), axis=1))
    return int(bad[0]) if bad.size else None


def _divergence(x: np.ndarray, dt: float) -> str:
    """Why the initial rollout's cost is not finite, for the user."""
    i = first_non_finite(x)
    if i is not None:
        return (f"the initial controls make the model diverge: its state is not finite from "
                f"step {i} (t = {i * dt:g} s); a smaller dt or smaller initial controls may "
                f"keep it finite")
    return "the initial controls make the model diverge: the initial trajectory's cost overflows"


def solve(pb: DDPProblem, progress=None, should_stop=None) -> DDPResult:
    """Iterate until the relative change of the cost is below ``pb.tolerance``."""
    started = time.perf_counter()
    u = np.ascontiguousarray(pb.u_init, dtype=np.float64).copy()
    w = np.zeros((pb.steps, pb.G.shape[0]))
    x0 = pb.x0.astype(np.float64).copy()
    gs = _weights(pb)
    x, cost = _rollout(pb, x0, u, w, gs)
    if not np.isfinite(cost):
        raise ValueError(_divergence(x, pb.dt))
    k, gains, vx, vxx, jacs = _arrays(pb)
    costs, mu, converged = [cost], pb.regularisation, False
    timings = {"derivatives_s": 0.0, "backward_s": 0.0, "forward_s": 0.0}
    new_x, new_u, new_w = np.empty_like(x), np.empty_like(u), np.empty_like(w)
    iterations, stop, backward_failed = 0, STOP_ITERATIONS, False
    while iterations < pb.max_iterations and not converged:
        if should_stop is not None and should_stop():
            from core.dp.problem import SolveCancelled
            accepted = len(costs) - 1     # progress reports only these
            raise SolveCancelled(f"cancelled after {counted(iterations, 'iteration')}"
                                 + (f" ({accepted} accepted)" if accepted != iterations else ""))
        t0 = time.perf_counter()
        kernels.linearize(*pb.linearization, pb.params, pb.dt, x, u, w, pb.correction, jacs)
        t1 = time.perf_counter()
        timings["derivatives_s"] += t1 - t0
        raised = gs.copy()
        ok, dv1, dv2 = _backward(pb, x0, x, u, w, jacs, mu, k, gains, vx, vxx, gs)
        while not ok and mu < MU_MAX:
            mu = max(mu * MU_FACTOR, MU_MIN)
            ok, dv1, dv2 = _backward(pb, x0, x, u, w, jacs, mu, k, gains, vx, vxx, gs)
        t2 = time.perf_counter()
        timings["backward_s"] += t2 - t1
        if not ok:
            stop, backward_failed = STOP_BACKWARD.format(cause=_backward_cause(pb)), True
            break
        if not np.array_equal(raised, gs):     # the objective changed with the weights
            cost = _rollout(pb, x0, u, w, gs)[1]
        dx0, dv1, dv2 = _initial_step(pb, x0, x, vx[0], vxx[0], mu, dv1, dv2)
        accepted = False
        for alpha in ALPHAS:
            start = x0 + alpha * dx0
            trial = kernels.forward(*pb.compiled, pb.params, pb.dt, pb.correction,
                                    start, x, u, w, k, gains, alpha, pb.x_ref, pb.P, pb.R,
                                    gs, pb.S, pb.feature_ref, new_x, new_u, new_w)
            trial += pb.boundary_terms(start, new_x[-1])[0] if np.isfinite(trial) else 0.0
            expected = alpha * dv1 + alpha * alpha * dv2
            if np.isfinite(trial) and (abs(expected) < 1e-12 * max(1.0, abs(cost))
                                       or (trial - cost) / expected > ACCEPT):
                accepted = True
                break
        timings["forward_s"] += time.perf_counter() - t2
        iterations += 1
        if not accepted:
            mu = min(max(mu * MU_FACTOR, MU_MIN), MU_MAX)
            if mu >= MU_MAX:
                stop = STOP_LINE_SEARCH
                break
            continue
        change = abs(trial - cost)
        x0 = start
        x, new_x, u, new_u, w, new_w = new_x, x, new_u, u, new_w, w
        cost = trial
        costs.append(cost)
        mu = max(mu / MU_FACTOR, MU_MIN) if mu > MU_MIN else 0.0
        converged = change <= pb.tolerance * abs(cost)    # relative, whatever the cost's scale
        stop = STOP_CONVERGED if converged else stop
        if progress is not None:
            progress(iterations, cost)
    kernels.linearize(*pb.linearization, pb.params, pb.dt, x, u, w, pb.correction, jacs)
    raised = gs.copy()
    has_policy = _final_policy(pb, x0, x, u, w, jacs, mu, k, gains, vx, vxx, gs)
    if not np.array_equal(raised, gs):   # that pass raised G: the final cost under the G_i reported
        costs[-1] = _rollout(pb, x0, u, w, gs)[1]
    if not has_policy:
        converged = False
        if not backward_failed:
            stop = f"{stop}; " + STOP_BACKWARD.format(cause=_backward_cause(pb))
        stop += STOP_NO_POLICY
    elif not backward_failed:
        failed = _final_failure(pb, x0, x, u, w, jacs, gs, gains, costs[-1])
        if failed:   # where the iterations ran out, both reasons
            converged, stop = False, failed if stop != STOP_ITERATIONS else f"{stop}; {failed}"
    m = u.shape[1]
    raise_ = (gs - pb.G)[:, 0, 0] if pb.minimax else np.zeros(pb.steps)
    return DDPResult(x, u, w, gains[:, :m].copy(), gains[:, m:].copy(), k.copy(), vx.copy(),
                     vxx.copy(), costs, converged, iterations, time.perf_counter() - started,
                     gs, raise_, timings, stop)


def _final_policy(pb, x0, x, u, w, jacs, mu, k, gains, vx, vxx, gs) -> bool:
    """The local policy of the final trajectory: a backward pass about it, regularised as
    much as it needs. A failed pass leaves the arrays part from it and part from an earlier
    pass about another trajectory, so where none succeeds they are NaN instead."""
    mu = max(mu, MU_MIN)
    while not _backward(pb, x0, x, u, w, jacs, mu, k, gains, vx, vxx, gs)[0]:
        if mu >= MU_MAX:
            for a in (k, gains, vx, vxx):
                a.fill(np.nan)
            return False
        mu = min(mu * MU_FACTOR, MU_MAX)
    return True


def _backward_cause(pb: DDPProblem) -> str:
    remedy = GAUSS_NEWTON if pb.second_order else ""
    if not pb.minimax:
        return "Q_uu is not positive definite" + remedy
    if pb.raise_G:
        return ("Q_uu, or for the saddle Q_uu − Q_uw Q_ww⁻¹ Q_wu, is not positive definite "
                "(G is raised where Q_ww is the cause)" + remedy)
    return ("Q_uu is not positive definite, or there is no saddle (Q_ww not negative definite: "
            "G is too small there, and raise_G raises it where it must)" + remedy)


def _final_failure(pb, x0, x, u, w, jacs, gs, gains, cost) -> str:
    """Why the final trajectory is no solution, or "" when it passes the necessary checks.
    Standard DDP: Q_uu is positive definite at every step with no regularisation. Minimax:
    the game with the weights G_i has a saddle at every step with no regularisation (a pass
    at μ = 0 that raises no G_i), and its w does at least as well for the maximiser as none
    against the same control policy."""
    k, probe_gains, vx, vxx, _ = _arrays(pb)
    ok, step, _ = _backward(pb, x0, x, u, w, jacs, 0.0, k, probe_gains, vx, vxx, gs.copy(), 0.0)
    if not ok and not pb.minimax:
        remedy = GAUSS_NEWTON if pb.second_order else ""
        return STOP_NO_MINIMUM.format(step=int(step), remedy=remedy)
    if not ok:
        remedy = "" if pb.raise_G else "; raise_G raises G where Q_ww is the cause"
        return STOP_NO_SADDLE.format(step=int(step), remedy=remedy)
    if not pb.minimax:
        return ""
    none = undisturbed_cost(pb, x0, x, u, gains)
    if not none <= cost + 1e-9 * max(1.0, abs(cost)):
        return STOP_NOT_BEST.format(none=none, cost=cost)
    return ""


def undisturbed_cost(pb: DDPProblem, x0, x, u, gains) -> float:
    """The objective of the control policy u + K_u (x' − x) run with no disturbance (w = 0)."""
    control_gains = gains.copy()
    control_gains[:, u.shape[1]:] = 0.0
    w = np.zeros((pb.steps, pb.G.shape[0]))
    return _rollout(pb, x0, u, w, np.zeros((pb.steps,) + pb.G.shape), x, control_gains)[1]


def _backward(pb, x0, x, u, w, jacs, mu, k, gains, vx, vxx, gs, raise_floor=None):
    _, g_n, h_n, _, _ = pb.boundary_terms(x0, x[-1])
    g_n, h_n = (np.ascontiguousarray(a, dtype=np.float64) for a in (g_n, h_n))
    _, analytic_jacobian, analytic = pb.linearization
    return kernels.backward(*pb.compiled, analytic_jacobian, analytic, pb.params, pb.dt, x, u, w,
                            jacs, pb.x_ref, pb.P, pb.R, gs, pb.S, pb.feature_ref, g_n, h_n,
                            float(mu), pb.second_order,
                            pb.raise_floor if raise_floor is None else raise_floor, k, gains, vx,
                            vxx)


def _initial_step(pb, x0, x, vx0, vxx0, mu, dv1, dv2):
    """The Newton step on x0 of V(x0) + Φ_p (zero unless ``optimise_x0``), and the expected
    change terms with it."""
    if not pb.optimise_x0:
        return np.zeros_like(x0), dv1, dv2
    _, _, _, g0, h0 = pb.boundary_terms(x0, x[-1])
    grad, hess = vx0 + g0, vxx0 + h0 + (mu + 1e-9) * np.eye(len(x0))
    try:
        step = -np.linalg.solve(hess, grad)
    except np.linalg.LinAlgError:
        return np.zeros_like(x0), dv1, dv2
    if not np.isfinite(step).all() or grad @ step >= 0:
        return np.zeros_like(x0), dv1, dv2
    return step, dv1 + grad @ step, dv2 + 0.5 * step @ hess @ step


__all__ = ["DDPResult", "solve"]
