"""DDP and minimax DDP against closed forms (LQR and the linear-quadratic game), their
finite-difference derivatives, the swing-leg model against MuJoCo, and the Sec. V recipe."""

import mujoco
import numpy as np
import pytest
from numba import njit

from core.ddp import DDPProblem, solve
from core.ddp.derivatives import (JACOBIAN_SIGNATURE, STEP_SIGNATURE, contracted_hessian,
                                  first_class, jacobian, jacobian_hessian)
from core.dp.problem import SolveCancelled
from core.experiments import get_experiment
from core.models import five_link
from core.models import swing_leg as leg

N_X, N_U, N_W = 3, 2, 2


@njit(cache=True)
def linear_step(x, u, w, p, dt, out):
    """x' = A x + B u + B_w w, with A, B, B_w packed row-major in p."""
    a, b, bw = p[:9].reshape(3, 3), p[9:15].reshape(3, 2), p[15:21].reshape(3, 2)
    out[:] = a @ x + b @ u
    if w.shape[0]:
        out += bw @ w


@njit(cache=True)
def quadratic_step(x, u, w, p, dt, out):
    """A map with known second derivatives: out_i = x_i + dt (x_0 u_0 + x_1², sin u_1, w_0 x_2)."""
    out[0] = x[0] + dt * (x[0] * u[0] + x[1] * x[1])
    out[1] = x[1] + dt * np.sin(u[1])
    out[2] = x[2] + dt * w[0] * x[2]


@njit(cache=True)
def quadratic_jacobian(x, u, w, p, dt, out):
    """``quadratic_step``'s F_v (3, 6), by hand."""
    out[:] = 0.0
    for i in range(3):
        out[i, i] = 1.0
    out[0, 0] += dt * u[0]
    out[0, 1], out[0, 3] = 2 * dt * x[1], dt * x[0]
    out[1, 4] = dt * np.cos(u[1])
    out[2, 2] += dt * w[0]
    out[2, 5] = dt * x[2]


def _system(seed=0):
    rng = np.random.default_rng(seed)
    a = np.eye(3) + 0.05 * rng.normal(size=(3, 3))
    b, bw = 0.1 * rng.normal(size=(3, 2)), 0.05 * rng.normal(size=(3, 2))
    return a, b, bw, np.concatenate([a.ravel(), b.ravel(), bw.ravel()])


def _problem(G, steps=40, second_order=True, seed=0):
    a, b, bw, p = _system(seed)
    x0 = np.array([1.0, -0.5, 0.3])
    return DDPProblem(linear_step, p, 0.01, x0, np.zeros((steps, N_U)), np.zeros((steps + 1, N_X)),
                      np.eye(3), 0.5 * np.eye(2), 10 * np.eye(3), G, second_order=second_order)


def _riccati(a, b, P, R, PN, steps, bw=None, G=None):
    """Gains of the finite-horizon LQR, or of the LQ game min_u max_w with −wᵀGw."""
    bz = b if bw is None else np.hstack([b, bw])
    rz = R if bw is None else np.block([[R, np.zeros((2, 2))], [np.zeros((2, 2)), -G]])
    s, gains = PN, []
    for _ in range(steps):
        k = -np.linalg.solve(rz + bz.T @ s @ bz, bz.T @ s @ a)
        s = P + a.T @ s @ a + a.T @ s @ bz @ k
        gains.append(k)
    return gains[::-1], s


def test_ddp_of_a_linear_quadratic_problem_is_the_riccati_solution():
    pb = _problem(np.zeros((0, 0)))
    r = solve(pb)
    a, b, _, _ = _system()
    gains, s0 = _riccati(a, b, pb.P, pb.R, pb.P_N, pb.steps)
    assert np.allclose(r.gains, np.array(gains), atol=1e-6)
    assert np.isclose(r.costs[-1], pb.x0 @ s0 @ pb.x0, rtol=1e-7)
    assert r.iterations <= 3 and r.converged and r.stop == "converged"


def test_a_design_that_cannot_take_a_step_says_why():
    # found by probing (2026-12-20): a job "succeeded" with 0 iterations and no reason
    from core.ddp.solver import STOP_BACKWARD, STOP_NO_POLICY
    from core.ddp.spec import problem_from_spec, summary

    spec = {"kind": "ddp", "model": "swing_leg", "method": "minimax", "dt": 0.01, "steps": 30,
            "x0": [0.26, 0, 0, 0], "x_goal": [-0.35, 0.35, 0, 0], "P": [1e12] * 4,
            "R": [1e-300] * 2, "P_N": [5000, 5000, 10, 10], "G": [20, 20], "max_iterations": 5}
    s = summary(solve(problem_from_spec(spec)))
    assert (s["accepted_iterations"], s["converged"]) == (0, False)
    assert s["stop"].startswith(STOP_BACKWARD.split(":")[0]) and "raise_G raises" in s["stop"]
    assert s["cost_final"] == s["cost_initial"]
    r = solve(problem_from_spec(spec))      # no pass succeeds about it: no policy either
    assert r.stop.endswith(STOP_NO_POLICY) and np.isnan(r.gains).all()
    assert summary(solve(problem_from_spec(dict(spec, P=[1] * 4, R=[1] * 2, method="ddp", G=None,
                                                max_iterations=1))))["stop"] == "max_iterations"


def test_minimax_ddp_of_a_linear_quadratic_game_is_its_saddle_point():
    G = 2.0 * np.eye(2)
    pb = _problem(G)
    r = solve(pb)
    a, b, bw, _ = _system()
    gains, s0 = _riccati(a, b, pb.P, pb.R, pb.P_N, pb.steps, bw, G)
    joint = np.array(gains)
    assert np.allclose(r.gains, joint[:, :2], atol=1e-6)
    assert np.allclose(r.disturbance_gains, joint[:, 2:], atol=1e-6)
    assert np.isclose(r.costs[-1], pb.x0 @ s0 @ pb.x0, rtol=1e-7)
    assert r.w.std() > 0  # the disturbance plays against the controller
    assert r.costs[-1] > solve(_problem(np.zeros((0, 0)))).costs[-1]


def test_ddp_on_a_learned_affine_correction_solves_the_corrected_system():
    """x' = F(x, u) + C_i (x, u, 1) (eq. 11): the gains are the Riccati gains of (A + ΔA,
    B + ΔB), whatever the drift c, and the trajectory obeys the corrected map."""
    steps = 40
    rng = np.random.default_rng(3)
    da, db, c = 0.05 * rng.normal(size=(3, 3)), 0.05 * rng.normal(size=(3, 2)), rng.normal(size=3)
    correction = np.tile(np.hstack([da, db, 0.1 * c[:, None]]), (steps, 1, 1))
    base = _problem(np.zeros((0, 0)), steps)
    pb = DDPProblem(base.step, base.params, base.dt, base.x0, base.u_init, base.x_ref, base.P,
                    base.R, base.P_N, base.G, correction=correction)
    r = solve(pb)
    a, b, _, _ = _system()
    gains, _ = _riccati(a + da, b + db, pb.P, pb.R, pb.P_N, steps)
    assert np.allclose(r.gains, np.array(gains), atol=1e-6)
    predicted = r.x[:-1] @ (a + da).T + r.u @ (b + db).T + 0.1 * c
    assert np.allclose(r.x[1:], predicted, atol=1e-12)
    with pytest.raises(ValueError, match="correction"):
        DDPProblem(base.step, base.params, base.dt, base.x0, base.u_init, base.x_ref, base.P,
                   base.R, base.P_N, base.G, correction=correction[:, :, :-1])


def test_regularisation_never_passes_for_a_saddle_where_the_game_has_none():
    """Found by probing (2026-12-25): μ subtracted from Q_ww made a game with no saddle pass the
    saddle test, and the iterations left the game. With the swing leg at dt = 5 ms and the
    paper's G, w came to cancel u (correlation −1) and the minimax objective fell to −134.7,
    below the 40.5 that standard DDP reaches without any disturbance, which no saddle can be.
    Such a game now stops at once; a game the damping of the controls carried through is
    checked at μ = 0 about its final trajectory."""
    from core.ddp.solver import STOP_BACKWARD, STOP_NO_SADDLE
    from core.ddp.spec import problem_from_spec
    spec = {"model": "swing_leg", "method": "minimax", "G": [20, 20], "dt": 0.005, "steps": 60,
            "x0": [0.2618, 0, 0, 0], "x_goal": [-0.349, 0.349, 0, 0], "P": [0.1] * 4,
            "R": [10, 10], "P_N": [5000, 5000, 10, 10], "max_iterations": 50}
    ddp = solve(problem_from_spec(dict(spec, method="ddp", G=None)))
    assert ddp.converged
    r = solve(problem_from_spec(spec))
    assert (r.converged, r.iterations) == (False, 0)
    from core.ddp import solver
    from core.ddp.solver import _backward_cause
    assert r.stop == (STOP_BACKWARD.format(cause=_backward_cause(problem_from_spec(spec)))
                      + solver.STOP_NO_POLICY)
    assert r.costs[-1] >= ddp.costs[-1] and not r.w.any()
    raised = solve(problem_from_spec(dict(spec, raise_G=True)))
    assert raised.converged and raised.weight_raise.max() > 0
    assert raised.costs[-1] >= ddp.costs[-1]
    lq = solve(_problem(0.2 * np.eye(2), second_order=False))  # μ on Q_uu carried it through
    assert STOP_NO_SADDLE.split(":")[0] in lq.stop and not lq.converged
    assert solve(_problem(1e-4 * np.eye(2))).stop.startswith(STOP_BACKWARD.split(":")[0])


def test_a_local_saddle_where_w_cancels_u_is_reported_as_none():
    """Found by probing (2026-12-25): with R far above G and G raised where w was already large,
    a design converged where w cancels u (cos −0.98) at a local saddle of the raised game. Its
    own control policy without any disturbance costs 123403, where its objective says 207: w
    is no best answer, since w = 0 does better for the maximiser."""
    from core.ddp.solver import undisturbed_cost
    from core.ddp.spec import problem_from_spec
    pb = problem_from_spec({
        "model": "swing_leg", "method": "minimax", "dt": 0.0068, "steps": 37,
        "x0": [0.203, 0.36, 0.141, 0.048], "x_goal": [0.262, 0.216, -0.033, 0.072],
        "P": [0.02406] * 4, "R": [260.8, 260.8], "P_N": [11.04, 0.2357, 79.65, 6725.0],
        "G": [17.37, 17.37], "raise_G": True, "second_order": False, "max_iterations": 30})
    r = solve(pb)
    gains = np.concatenate([r.gains, r.disturbance_gains], axis=1)
    assert undisturbed_cost(pb, r.x[0], r.x, r.u, gains) > 100 * r.costs[-1]
    assert not r.converged and r.stop.startswith("no saddle: the design's control policy run "
                                                 "with no disturbance costs 123")
    # a sound design passes: the paper's swing-leg task, whose w = 0 costs less than its w
    pb = problem_from_spec({
        "model": "swing_leg", "method": "minimax", "dt": 0.001, "steps": 300,
        "x0": [0.2618, 0, 0, 0], "x_goal": [-0.349, 0.349, 0, 0], "P": [0.1] * 4,
        "R": [10, 10], "P_N": [5000, 5000, 10, 10], "G": [20, 20], "raise_G": True})
    sound = solve(pb)
    gains = np.concatenate([sound.gains, sound.disturbance_gains], axis=1)
    assert sound.converged
    assert undisturbed_cost(pb, sound.x[0], sound.x, sound.u, gains) < sound.costs[-1]


def _raised_game(a, b, bw, P, R, PN, weights, mu):
    """Gains and value of the LQ game with G_i per step, regularised by μ like the solver."""
    bz, s, gains = np.hstack([b, bw]), PN, []
    for G in weights[::-1]:
        rz = np.block([[R + 0.5 * mu * np.eye(2), np.zeros((2, 2))],
                       [np.zeros((2, 2)), -G - 0.5 * mu * np.eye(2)]])
        q = rz + bz.T @ s @ bz
        assert np.linalg.eigvalsh(q[2:, 2:]).max() < 0        # the maximiser's stage is concave
        k = -np.linalg.solve(q, bz.T @ s @ a)
        s = P + a.T @ s @ a + a.T @ s @ bz @ k
        gains.append(k)
    return np.array(gains[::-1]), s


def test_raising_G_where_there_is_no_saddle_solves_the_raised_game_exactly():
    """G = 0.2 I leaves this game without a saddle at most steps. With ``raise_G`` those
    steps' weights rise (the last few, where V is still small, keep G), and the design is the
    saddle point of the game with the weights it reports: its value and, at the solver's
    final regularisation, its gains are that game's Riccati solution."""
    from core.ddp.solver import MU_MIN
    G = 0.2 * np.eye(2)
    plain = solve(_problem(G, second_order=False))      # w grows without bound, no saddle
    assert not plain.converged and plain.costs[-1] > 1e6
    base = _problem(G, second_order=False)
    pb = DDPProblem(base.step, base.params, base.dt, base.x0, base.u_init, base.x_ref, base.P,
                    base.R, base.P_N, G, second_order=False, raise_G=True)
    r = solve(pb)
    assert r.converged and np.all(r.weight_raise >= 0)
    assert r.weight_raise[:20].min() > 0 and np.all(r.weight_raise[-3:] == 0)
    assert np.allclose(r.disturbance_weights, G + r.weight_raise[:, None, None] * np.eye(2))
    a, b, bw, _ = _system()
    _, value = _raised_game(a, b, bw, pb.P, pb.R, pb.P_N, r.disturbance_weights, 0.0)
    assert np.isclose(r.costs[-1], pb.x0 @ value @ pb.x0, rtol=1e-9)
    gains, _ = _raised_game(a, b, bw, pb.P, pb.R, pb.P_N, r.disturbance_weights, MU_MIN)
    assert np.allclose(r.gains, gains[:, :2], atol=1e-5)
    assert np.allclose(r.disturbance_gains, gains[:, 2:], atol=1e-5)
    with pytest.raises(ValueError, match="raise_G"):
        DDPProblem(base.step, base.params, base.dt, base.x0, base.u_init, base.x_ref, base.P,
                   base.R, base.P_N, np.zeros((0, 0)), raise_G=True)


def test_a_raise_in_the_last_backward_pass_is_in_the_reported_cost():
    """Found by probing (2026-12-25): the backward pass about the final trajectory, which
    gives the local policy, can raise G once more. The reported cost was then that of the
    weights before it, while ``weight_raise`` and the gains were those after it."""
    from core.ddp.solver import _rollout
    from core.ddp.spec import problem_from_spec
    pb = problem_from_spec({"model": "swing_leg", "method": "minimax", "raise_G": True,
                            "dt": 0.001, "steps": 300, "x0": [-0.3, 0.6, 0, 0],
                            "x_goal": [0.4, 0.2, 0, 0], "P": [0.1] * 4, "R": [10, 10],
                            "P_N": [5000, 5000, 10, 10], "G": [0.05, 0.05], "max_iterations": 1})
    r = solve(pb)
    assert r.weight_raise.max() > 0
    assert np.allclose(r.disturbance_weights, pb.G + r.weight_raise[:, None, None] * np.eye(2))
    assert r.costs[-1] == pytest.approx(_rollout(pb, r.x[0], r.u, r.w, r.disturbance_weights)[1],
                                        rel=1e-12)


def test_the_saddle_test_agrees_with_the_eigenvalues():
    """Q_zz is a saddle when Q_ww < 0 and Q_uu − Q_uw Q_ww⁻¹ Q_wu > 0 (Cholesky factors)."""
    from core.ddp.q_function import is_saddle
    rng = np.random.default_rng(5)
    n, m, k = 3, 2, 2
    seen = set()
    for _ in range(400):
        a = rng.normal(size=(n + m + k, n + m + k))
        Q = a + a.T + np.diag(np.r_[np.zeros(n), rng.uniform(-2, 4, m), rng.uniform(-4, 2, k)])
        quu, quw, qww = Q[n:n + m, n:n + m], Q[n:n + m, n + m:], Q[n + m:, n + m:]
        expected = bool(np.linalg.eigvalsh(qww).max() < 0 and np.linalg.eigvalsh(
            quu - quw @ np.linalg.solve(qww, quw.T)).min() > 0)
        got = is_saddle(Q, n, m, np.empty((k, k)), np.empty((k, m)), np.empty((m, m)))
        assert got == expected
        seen.add(got)
    assert seen == {True, False}
    spd = np.eye(n + m) * 2.0           # standard DDP: no disturbance, Q_uu > 0 decides
    assert is_saddle(spd, n, m, np.empty((0, 0)), np.empty((0, m)), np.empty((m, m)))
    spd[n, n] = -1.0
    assert not is_saddle(spd, n, m, np.empty((0, 0)), np.empty((0, m)), np.empty((m, m)))


def test_finite_difference_derivatives_match_the_analytic_ones():
    x, u, w = np.array([0.3, -0.7, 1.1]), np.array([0.4, 0.9]), np.array([-0.6])
    v, dt = np.concatenate([x, u, w]), 0.1
    jac = np.empty((3, 6))
    jacobian(quadratic_step, v, 3, 2, np.zeros(1), dt, jac, np.empty(6), np.empty(3), np.empty(3))
    exact = np.eye(3, 6)
    exact[0, :4] += dt * np.array([u[0], 2 * x[1], 0, x[0]])
    exact[1, 4] += dt * np.cos(u[1])
    exact[2, 2] += dt * w[0]
    exact[2, 5] += dt * x[2]
    assert np.allclose(jac, exact, atol=1e-9)
    lam, hess = np.array([2.0, -1.0, 0.5]), np.empty((6, 6))
    contracted_hessian(quadratic_step, v, 3, 2, np.zeros(1), dt, lam, hess, np.empty(3))
    expected = np.zeros((6, 6))
    expected[0, 3] = expected[3, 0] = lam[0] * dt     # ∂²/∂x0∂u0
    expected[1, 1] = 2 * lam[0] * dt                  # ∂²/∂x1²
    expected[4, 4] = -lam[1] * dt * np.sin(u[1])      # ∂²/∂u1²
    expected[2, 5] = expected[5, 2] = lam[2] * dt     # ∂²/∂x2∂w0
    assert np.allclose(hess, expected, atol=1e-6)
    # from the analytic Jacobian: first differences of an exact gradient, far closer
    analytic = first_class(quadratic_jacobian, JACOBIAN_SIGNATURE)
    jacobian_hessian(analytic, v, 3, 2, np.zeros(1), dt, lam, hess)
    assert np.allclose(hess, expected, rtol=0, atol=1e-9)


def test_the_swing_legs_analytic_jacobian_matches_finite_differences():
    """The RK4 step's chained stage Jacobians against central differences of the step, with
    and without disturbances, friction on; the differences' own error is about 1e-10."""
    p = leg.params(hip_friction=0.02, knee_friction=0.05)
    step = first_class(leg.step, STEP_SIGNATURE)
    rng = np.random.default_rng(4)
    for k in range(40):
        x, u = rng.uniform(-2, 2, 4), rng.uniform(-1, 1, 2)
        w = rng.uniform(-1, 1, 2) if k % 2 else np.zeros(0)
        v, d = np.concatenate([x, u, w]), 6 + w.shape[0]
        analytic, differences = np.empty((4, d)), np.empty((4, d))
        leg.jacobian(x, u, w, p, 0.001, analytic)
        jacobian(step, v, 4, 2, p, 0.001, differences, np.empty(d), np.empty(4), np.empty(4))
        assert np.allclose(analytic, differences, rtol=0, atol=1e-8 * np.abs(differences).max())


def test_a_solve_with_the_analytic_jacobian_reaches_the_finite_difference_solve():
    """Both ways to the derivatives (the analytic Jacobian and its differences for the Hessian;
    differences of the step for both) lead the swing-leg minimax design, second order, to the
    same trajectory and gains, and the models of ``ddp`` jobs carry their analytic Jacobians."""
    from core.ddp.spec import MODELS
    assert MODELS["swing_leg"].jacobian is leg.jacobian
    assert MODELS["five_link"].jacobian is five_link.jacobian
    v = get_experiment("morimoto2003_swing_leg").validate({"trials": 1})
    from core.experiments.morimoto2003_swing_leg import _path, run_pd
    path = _path(np.radians([15, 0]), np.radians([-20, 20]), 300, 0.001)
    x, u = run_pd(leg.params(), path, np.array([1.0, 0.5]), np.array([0.05, 0.02]), 0.001)
    x[-1] = [*np.radians([-20, 20]), 0, 0]
    results = [solve(DDPProblem(leg.step, leg.params(), 0.001, x[0], u, x, 0.1 * np.eye(4),
                                10 * np.eye(2), np.diag([5000.0, 5000.0, 10.0, 10.0]),
                                v["G"] * np.eye(2), max_iterations=v["max_iterations"],
                                raise_G=True, jacobian=analytic))
               for analytic in (leg.jacobian, None)]
    ours, differenced = results
    assert ours.iterations == differenced.iterations and ours.costs[-1] < 0.5 * ours.costs[0]
    assert np.isclose(ours.costs[-1], differenced.costs[-1], rtol=1e-7)
    assert np.allclose(ours.gains, differenced.gains, rtol=0, atol=1e-5 * np.abs(ours.gains).max())
    assert np.allclose(ours.x, differenced.x, atol=1e-7)


def test_swing_leg_accelerations_match_mujoco_for_its_mjcf():
    p = leg.params(hip_friction=0.02, knee_friction=0.05)
    model = mujoco.MjModel.from_xml_string(leg.mjcf(p))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x, tau = rng.uniform(-1.5, 1.5, 4), rng.uniform(-1.0, 1.0, 2)
        data.qpos[:], data.qvel[:], data.ctrl[:] = x[:2], x[2:], tau
        mujoco.mj_forward(model, data)
        qdd = np.empty(2)
        leg.accelerations(x, tau, p, qdd)
        assert np.allclose(qdd, data.qacc, rtol=1e-8, atol=1e-12)


def test_full_ddp_and_ilqr_reach_the_same_swing_leg_optimum():
    v = get_experiment("morimoto2003_swing_leg").validate({"trials": 1})
    from core.experiments.morimoto2003_swing_leg import _path, design, run_pd
    steps = 300
    path = _path(np.radians([15, 0]), np.radians([-20, 20]), steps, 0.001)
    x, u = run_pd(leg.params(), path, np.array([1.0, 0.5]), np.array([0.05, 0.02]), 0.001)
    x[-1] = [*np.radians([-20, 20]), 0, 0]
    full = design(v, x, u, minimax=False)
    gauss_newton = design({**v, "second_order": 0}, x, u, minimax=False)
    assert full.converged and gauss_newton.converged
    assert np.isclose(full.costs[-1], gauss_newton.costs[-1], rtol=1e-6)
    assert full.costs[-1] < 0.5 * full.costs[0]


def test_bad_ddp_problems_are_refused_with_the_reason():
    base = _problem(np.zeros((0, 0)))
    cases = [({"R": -np.eye(2)}, "positive definite"), ({"x_ref": np.zeros((5, 3))}, "x_ref"),
             ({"P": np.ones((2, 2))}, "3×3"), ({"G": np.diag([1.0, -1.0])}, "positive definite"),
             ({"x0": np.array([np.nan, 0, 0])}, "finite")]
    for change, reason in cases:
        with pytest.raises(ValueError, match=reason):
            DDPProblem(**{**_fields(base), **change})


def _fields(pb: DDPProblem) -> dict:
    return {f: getattr(pb, f) for f in ("step", "params", "dt", "x0", "u_init", "x_ref", "P", "R",
                                        "P_N", "G")}


def test_a_diverging_initial_rollout_names_the_step_where_it_left_the_finite_numbers():
    # the swing leg at dt = 1 s: found by probing the ddp kind, whose message blamed the controls
    coarse = DDPProblem(leg.step, leg.params(), 1.0, np.array([0.26, 0.0, 0.0, 0.0]),
                        np.zeros((60, 2)), np.zeros((61, 4)), 0.1 * np.eye(4), 10 * np.eye(2),
                        np.diag([5000.0, 5000.0, 10.0, 10.0]), np.zeros((0, 0)))
    with pytest.raises(ValueError, match=r"not finite from step \d+ \(t = \d+ s\); a smaller dt"):
        solve(coarse)
    pb = _problem(np.zeros((0, 0)))
    with pytest.raises(ValueError, match="the initial trajectory's cost overflows"):
        solve(DDPProblem(**{**_fields(pb), "u_init": np.full_like(pb.u_init, 1e300)}))


def test_the_swing_leg_recipe_says_when_its_pd_servo_or_its_trials_diverge():
    recipe = get_experiment("morimoto2003_swing_leg")
    with pytest.raises(ValueError, match=r"PD servo's nominal trajectory diverges .* too stiff "
                                         r"for dt = 0.001 s"):
        recipe.run(recipe.validate({"kd_knee": 1.5}))
    stiff = recipe.run(recipe.validate({"trials": 2, "friction_max": 1e9, "max_iterations": 2}))
    assert stiff.summary["diverged"] == {"pd": 2, "ddp": 2, "minimax": 2}
    assert all(np.isnan(v) for v in stiff.summary["table7"].values())


def test_the_swing_leg_recipe_keeps_the_papers_ordering():
    recipe = get_experiment("morimoto2003_swing_leg")
    result = recipe.run(recipe.validate({"trials": 4}))
    t7, t8 = result.summary["table7"], result.summary["table8"]
    assert t8["ddp"] < t8["minimax"] < t8["pd"]  # Table VIII: both DDPs well below the servo
    assert t7["minimax"] < t7["ddp"]             # Table VII: minimax deviates least
    assert {"ddp_gains", "minimax_w", "minimax_costs", "nominal_x"} <= set(result.artifacts)
    with pytest.raises(ValueError, match="positive"):
        recipe.validate({"R": 0.0})
    with pytest.raises(ValueError, match=r"whole number of steps of 'dt' \(got 428.6 steps\)"):
        recipe.validate({"dt": 0.0007})          # 0.3 s would have run as 0.3003 s
    reported = []
    stopped = r"cancelled in stage 3 of 3 \(the trials\), 0 trials run"
    with pytest.raises(SolveCancelled, match=stopped):
        recipe.run(recipe.validate({"trials": 4}), reported.append, lambda: len(reported) == 3)
    assert [r["stage"] for r in reported] == ["the ddp design", "the minimax design", "the trials"]
    reported.clear()                  # inside a design: the design's count and the stage
    with pytest.raises(SolveCancelled,
                       match=r"^cancelled in stage 1 of 3 \(the ddp design\): after 0 iterations$"):
        recipe.run(recipe.validate({"trials": 4}), reported.append, lambda: len(reported) == 1)


def test_the_walking_recipe_designs_cheaper_periodic_steps_than_the_pd_servo():
    recipe = get_experiment("morimoto2003")
    values = recipe.validate({"max_iterations": 4, "steps": 3, "max_steps": 3,
                              "settle_steps": 8, "second_order": 0, "swing_leg": 0,
                              "friction_sweep": 0, "learning_rounds": 1,
                              "learning_steps": 2, "stored_steps": 2})
    reported = []
    result = recipe.run(values, reported.append)
    s = result.summary
    for m in ("ddp", "minimax"):
        assert s["designs"][m]["cost_final"] < 0.6 * s["designs"][m]["cost_initial"]
    # each design's summary is a ddp job's, with its time per part
    assert set(s["designs"]) == {"ddp", "minimax", "minimax_learned"}
    assert all(d["wall_s"] >= d["forward_s"] > 0 for d in s["designs"].values())
    assert set(s["table2"]) == set(s["table5"]) == {"pd", "ddp", "minimax"}
    assert s["table2"]["pd"] is not None and 0.3 < s["table2_speed"]["pd"] < 0.5
    assert {"ddp_gains", "minimax_w", "nominal_x", "ddp_value_x", "minimax_learned_u",
            "walk_pd_torques"} <= set(result.artifacts)
    assert set(s["table6"]) == {"without", "with"}
    assert [r["steps_walked"] for r in s["table6_rounds"]][:1] == [2]
    assert s["table6_rounds"][0]["step_samples"] > 100 and len(s["table6_rounds"]) == 2
    # the learned design's states follow from its controls, disturbances and the stored ΔF̂
    # (found by probing, 2026-12-25: without ΔF̂ they could not be reproduced)
    from core.models.five_link.dynamics import step as five_link_step
    x, u, w = (result.artifacts[f"minimax_learned_{k}"][0] for k in ("x", "u", "w"))
    C, c_axes, _ = result.artifacts["minimax_learned_correction"]
    assert C.shape == (len(u), 10, 15) and [a["name"] for a in c_axes] == ["step", "state", "term"]
    p, nxt = five_link.params(), np.empty(10)
    for i in range(len(u)):
        five_link_step(x[i], u[i], w[i], p, 0.002, nxt)
        assert np.allclose(nxt + C[i] @ np.concatenate([x[i], u[i], [1.0]]), x[i + 1],
                           rtol=1e-9, atol=1e-12)
    states, axes, attrs = result.artifacts["walk_minimax_states"]
    strikes = result.artifacts["walk_minimax_strikes"][0]
    assert strikes.shape == (2, 4) and len(states) == strikes[-1, 0] + 1 and attrs["dt"] == 0.002
    assert "table7" not in s
    with pytest.raises(ValueError, match="dt"):
        recipe.validate({"dt": 0.01})
    # found by probing (2026-12-25): 0 stored whole walks, and a factor 0 no large friction
    with pytest.raises(ValueError, match="stored_steps"):
        recipe.validate({"stored_steps": 0})
    with pytest.raises(ValueError, match=r"'large_factor' must lie in \[1, "):
        recipe.validate({"large_factor": 0})
    assert [(r["stage"], r["stage_index"], r["stages"]) for r in reported] == [
        (name, i + 1, 7) for i, name in enumerate(
            ["the PD servo's nominal step", "the ddp design", "the minimax design",
             "the walks of table2", "the walks of table4", "the walks of table5",
             "table6: learning the error model"])]

    # a cancel is honoured between the stages and inside a design
    reported.clear()
    # found by probing (2026-12-25): the design's own message named no stage
    with pytest.raises(SolveCancelled,
                       match=r"^cancelled in stage 3 of 7 \(the minimax design\): after 0 iterations$"):
        recipe.run(values, reported.append, lambda: len(reported) == 3)
    assert [r["stage"] for r in reported][-1] == "the minimax design"


def test_one_numba_iteration_matches_the_numpy_reference():
    """Gauss–Newton passes agree to 1e-6. With the finite-difference Hessian of V_x·F, whose
    rounding noise (ε |V_x·F| / h², about 1e-5 here) differs between the two summation
    orders, the gains agree to 1e-4 of the largest gain."""
    from core.ddp import kernels, numpy_reference, solver
    steps = 40
    path = np.linspace([0.3, 0.0, 0.0, 0.0], [-0.3, 0.4, 0.0, 0.0], steps + 1)
    u = 0.05 * np.ones((steps, 2))
    for G in (np.zeros((0, 0)), 200 * np.eye(2)):  # a G for which the game has a saddle at μ = 0
        for second_order, rtol in ((False, 1e-6), (True, 1e-4)):
            scale = 1.0 if not second_order else None
            pb = DDPProblem(leg.step, leg.params(), 0.001, path[0], u, path, 0.1 * np.eye(4),
                            10 * np.eye(2), np.diag([5000.0, 5000.0, 10.0, 10.0]), G,
                            second_order=second_order)
            w = np.zeros((steps, G.shape[0]))
            gs = solver._weights(pb)
            x, _ = solver._rollout(pb, pb.x0, u, w, gs)
            k, gains, vx, vxx, jacs = solver._arrays(pb)
            kernels.linearize(*pb.linearization, pb.params, pb.dt, x, u, w, pb.correction, jacs)
            ok, dv1, _ = solver._backward(pb, pb.x0, x, u, w, jacs, 0.0, k, gains, vx, vxx, gs)
            ref_k, ref_gains, ref_dv1, _ = numpy_reference.backward(
                numpy_reference.swing_leg_step, pb, x, u, w)
            assert ok
            for ours, ref in ((k, ref_k), (gains, ref_gains)):
                atol = 1e-9 if scale else rtol * np.abs(ref).max()
                assert np.allclose(ours, ref, rtol=rtol, atol=atol)
            assert np.isclose(dv1, ref_dv1, rtol=rtol)


def test_ddp_policies_walk_the_five_link_biped_at_a_fraction_of_the_servos_cost():
    """Tables II and IV: the DDP designs' local policies walk and cost well below the servo.
    Table VI: one round of learning the large friction's error lowers minimax's cost. (With
    G at 100 times the paper's, where the game has a saddle without raising G.)"""
    recipe = get_experiment("morimoto2003")
    s = recipe.run(recipe.validate({"second_order": 0, "steps": 30, "max_steps": 30,
                                    "swing_leg": 0, "learning_rounds": 1, "friction_sweep": 0,
                                    "G_ankle": 500.0, "G_joint": 2000.0, "raise_G": 0})).summary
    assert s["designs"]["minimax"]["G_raised_steps"] == 0
    for table in ("table2", "table4"):
        assert s[f"{table}_steps"] == {"pd": 30, "ddp": 30, "minimax": 30}
        for m in ("ddp", "minimax"):
            assert s[table][m] < 0.5 * s[table]["pd"], s[table]
    assert s["table6_steps"] == {"without": 30, "with": 30}
    assert s["table6"]["with"] < 0.9 * s["table6"]["without"], s["table6"]


def test_minimax_with_the_papers_G_raised_outlasts_ddp_under_large_friction():
    """Table V's contrast, at 9.5 times the base friction: the servo and standard DDP fall,
    minimax DDP (the paper's G, raised where the game has no saddle) walks the 1000 steps."""
    recipe = get_experiment("morimoto2003")
    s = recipe.run(recipe.validate({"steps": 2, "large_factor": 9.5, "swing_leg": 0,
                                    "friction_sweep": 0, "learning_rounds": 1,
                                    "learning_steps": 2, "stored_steps": 1})).summary
    assert s["designs"]["minimax"]["G_raised_steps"] > 0
    assert s["table5"]["minimax"] == 1000
    assert s["table5"]["ddp"] < 50 and s["table5"]["pd"] < 50, s["table5"]


def test_integer_weights_are_taken_as_floats():
    """JSON gives integers for "G": [5, 20]; the compiled kernels need float64."""
    base = _problem(2.0 * np.eye(2))

    def problem(dtype):
        return DDPProblem(base.step, base.params, base.dt, base.x0, base.u_init, base.x_ref,
                          np.eye(3, dtype=dtype), np.eye(2, dtype=dtype),
                          10 * np.eye(3, dtype=dtype), 2 * np.eye(2, dtype=dtype))

    whole = problem(int)
    assert whole.G.dtype == np.float64 and whole.P.dtype == np.float64
    assert np.array_equal(solve(whole).gains, solve(problem(float)).gains)


_CACHE_PROBE = """
import json
import numpy as np
from core.ddp import DDPProblem, kernels, solve
from core.models import five_link, swing_leg as leg
from core.models.five_link import walker
path = np.linspace([0.3, 0.0, 0.0, 0.0], [-0.3, 0.4, 0.0, 0.0], 21)
solve(DDPProblem(leg.step, leg.params(), 0.001, path[0], 0.05 * np.ones((20, 2)), path,
                 0.1 * np.eye(4), 10 * np.eye(2), 100 * np.eye(4), 200 * np.eye(2),
                 max_iterations=2))
five_link.walk(five_link.params(), steps=2, dt=0.002)
kernels_used = {"linearize": kernels.linearize, "backward": kernels.backward,
                "forward": kernels.forward, "swing leg step": leg.step, "walk": walker._walk}
print(json.dumps({name: [sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values())]
                  for name, k in kernels_used.items()}))
"""


def test_a_new_process_finds_the_sweeps_and_the_walk_in_the_kernel_cache():
    """The sweeps take the model's step, and the walk its controller, as typed first-class
    functions, so Numba's disk cache serves them to every process: the second of two processes
    compiles none of them again (as plain dispatcher arguments they missed it every time)."""
    import json
    import os
    import subprocess
    import sys
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = {**os.environ, "PYTHONPATH": root}
    for _ in range(2):
        done = subprocess.run([sys.executable, "-c", _CACHE_PROBE], cwd=root, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
    counts = json.loads(done.stdout.strip().splitlines()[-1])
    assert all(hits >= 1 and misses == 0 for hits, misses in counts.values()), counts


def test_standard_ddp_reports_a_final_trajectory_that_is_no_local_minimum():
    """Found by probing (2026-12-25): a design stopped at max_iterations where Q_uu of the
    second-order model was indefinite along its final trajectory, and said only
    max_iterations. The same check as minimax's now names it; a converged design passes."""
    from core.ddp.solver import STOP_NO_MINIMUM
    from core.ddp.spec import problem_from_spec
    spec = {"model": "swing_leg", "method": "ddp", "dt": 0.01, "steps": 33,
            "x0": [-0.74, -0.268, -0.238, -0.513], "x_goal": [-0.823, -0.32, 1.849, -0.165],
            "P": [63.174, 0.013, 0.018, 0.013], "R": [0.046, 0.001],
            "P_N": [202.153, 1518.674, 21.245, 9.61], "max_iterations": 1}
    early = solve(problem_from_spec(spec))
    assert early.stop.startswith("max_iterations; " + STOP_NO_MINIMUM.split(":")[0])
    assert "second_order false" in early.stop and not early.converged
    done = solve(problem_from_spec(dict(spec, max_iterations=100)))
    assert (done.stop, done.converged) == ("converged", True)
    assert done.costs[-1] < early.costs[-1]


def test_convergence_is_judged_relative_to_the_cost_at_any_scale():
    """Found by probing (2026-12-25): the change was divided by max(1, |J|), so a cost below 1
    "converged" on an absolute change, short of its optimum (a swing leg with its weights
    scaled by 1e-9 stopped 2 % above it)."""
    from core.ddp.spec import problem_from_spec
    spec = {"model": "swing_leg", "dt": 0.01, "steps": 30, "x0": [0.26, 0, 0, 0],
            "x_goal": [-0.35, 0.35, 0, 0], "second_order": False}
    costs = []
    for s in (1.0, 1e-9):
        r = solve(problem_from_spec(dict(spec, P=[0.1 * s] * 4, R=[10 * s] * 2,
                                         P_N=[5000 * s, 5000 * s, 10 * s, 10 * s])))
        assert r.converged
        costs.append(r.costs[-1] / s)
    assert costs[1] == pytest.approx(costs[0], rel=1e-6)
    with pytest.raises(ValueError, match="relative change"):
        problem_from_spec(dict(spec, P=[1] * 4, R=[1] * 2, P_N=[1] * 4, tolerance=1.0))


def test_the_local_policy_comes_from_one_backward_pass_about_the_final_trajectory():
    """Found by probing (2026-12-25): where the last pass failed at its regularisation, the
    gains were part that pass's and part an earlier one's about another trajectory. The pass
    is now regularised until it succeeds; where none does, the gains and value are NaN."""
    from core.ddp import kernels, solver
    from core.ddp.spec import problem_from_spec
    spec = {"model": "swing_leg", "dt": 0.0029160875947921044, "steps": 3,
            "x0": [0.40061554660246157, -0.4440706931313344, -0.006835280274587907,
                   -0.09989799075626604],
            "x_goal": [0.031107958806864566, -0.4387463050566921, 0.0, 0.0],
            "P": [0.03301693523325882, 0.0, 0.0, 0.0],
            "R": [0.0013054613633440057, 0.011739080644078763],
            "P_N": [587.3215344660932, 0.43302477577736154, 0.25365856011536714,
                    664.8484356281543], "max_iterations": 10}
    pb = problem_from_spec(spec)
    r = solve(pb)
    k, gains, vx, vxx, jacs = solver._arrays(pb)
    kernels.linearize(*pb.linearization, pb.params, pb.dt, r.x, r.u, r.w, pb.correction, jacs)
    mu = solver.MU_MIN
    while not solver._backward(pb, r.x[0], r.x, r.u, r.w, jacs, mu, k, gains, vx, vxx,
                               solver._weights(pb))[0]:
        mu *= solver.MU_FACTOR
    assert mu > solver.MU_MIN            # the case: a pass at the smallest μ fails here
    assert np.array_equal(r.gains, gains[:, :2]) and np.array_equal(r.value_xx, vxx)
