"""PI²-WG (Anjidani et al. 2017): the update of Table 1 against a literal transcription, the
Sec. 7.1 cost terms, the scenarios, the spec checks and a short learning run."""

import dataclasses
import json
import math
import pathlib

import numpy as np
import pytest

from core.models.rabbit import walk as W
from core.pi2 import cost as C
from core.pi2 import learning
from core.pi2 import scenarios as S
from core.pi2.learning import (Settings, Walks, controller_params, gait_statistics, learn,
                               plant_params)
from core.pi2.spec import (continuation, continuation_names, record_bytes, result_artifacts,
                           result_bytes, settings_from_spec, summary, walk_artifacts)
from core.pi2.update import probabilities, projected_noise, simplified_update, update


def _table1(theta, eps, gt, Q, phi, sigma2, lam):
    """Table 1 line by line: loops over i, k and d."""
    K, N, L1 = gt.shape
    R = [lam / s2 * np.eye(L1) for s2 in sigma2]
    Rinv = [np.linalg.inv(r) if lam > 0 else s2 * np.eye(L1) for r, s2 in zip(R, sigma2)]
    M = np.empty((K, N, 4, L1, L1))
    for k in range(K):
        for j in range(N):
            g = gt[k, j]
            for d in range(4):
                M[k, j, d] = Rinv[d] @ np.outer(g, g) / (g @ Rinv[d] @ g)
    dtheta_i = np.zeros((N, 4, L1))
    for i in range(N):
        cost = np.empty(K)
        for k in range(K):
            cost[k] = phi[k] + Q[k, i:].sum()
            if lam > 0:
                for j in range(i, N):
                    for d in range(4):
                        v = theta[d] + M[k, j, d] @ eps[k, d]
                        cost[k] += 0.5 * v @ R[d] @ v
        expo = -10 * (cost - cost.min()) / (cost.max() - cost.min()) if cost.max() > cost.min() else np.zeros(K)
        P = np.exp(expo) / np.exp(expo).sum()
        for d in range(4):
            dtheta_i[i, d] = sum(P[k] * M[k, i, d] @ eps[k, d] for k in range(K))
    w = N - np.arange(N)
    return np.einsum("i,idm->dm", w, dtheta_i) / w.sum()


@pytest.mark.parametrize("lam", [0.0, 0.1])
def test_update_matches_table1(lam):
    rng = np.random.default_rng(0)
    K, N, L1 = 5, 12, 4
    theta = rng.normal(3, 0.2, (4, L1))
    sigma2 = S.NOISE_SHARES * 0.002
    eps = rng.standard_normal((K, 4, L1)) * np.sqrt(sigma2)[None, :, None]
    gt = rng.normal(0, 100, (K, N, L1))
    Q = rng.uniform(0, 1e4, (K, N))
    phi = rng.uniform(0, 1e5, K)
    np.testing.assert_allclose(update(theta, eps, gt, Q, phi, sigma2, lam),
                               _table1(theta, eps, gt, Q, phi, sigma2, lam), rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("coefficients", [2, 5, 7, 8, 13, 21])
def test_projected_noise_sums_like_numpys_einsum(coefficients):
    """The kernel sums in einsum's order, so the learnings stay those of the einsum expression
    to the bit (8 and more coefficients take einsum's blocks of eight; odd counts its padding)."""
    rng = np.random.default_rng(coefficients)
    gt = rng.standard_normal((3, 50, coefficients)) * np.exp(rng.uniform(-8, 8, (3, 50, 1)))
    gt[1, 4] = 0.0                                  # a zero g̃: its norm counts as 1
    eps = rng.standard_normal((3, 4, coefficients)) * 0.05
    norm = np.einsum("knm,knm->kn", gt, gt)
    along = np.einsum("knm,kdm->knd", gt, eps) / np.where(norm > 0, norm, 1.0)[:, :, None]
    expected = along[..., None] * gt[:, :, None, :]
    np.testing.assert_array_equal(projected_noise(gt, eps), expected)


def test_update_follows_the_cheapest_rollout():
    """With one rollout far cheaper at every t, δΘ ≈ that rollout's projected noise."""
    rng = np.random.default_rng(1)
    K, N, L1 = 6, 20, 4
    gt = np.tile(rng.normal(0, 1, L1), (K, N, 1))
    eps = rng.normal(0, 0.05, (K, 4, L1))
    Q = np.full((K, N), 1e3)
    Q[2] = 0.0
    d = update(np.zeros((4, L1)), eps, gt, Q, np.zeros(K), np.ones(4))
    g = gt[0, 0]
    projected = np.outer(eps[2] @ g, g) / (g @ g)
    weight = 1 / (1 + (K - 1) * np.exp(-10))
    np.testing.assert_allclose(d, weight * projected + (1 - weight) / (K - 1) * sum(
        np.outer(eps[k] @ g, g) / (g @ g) for k in range(K) if k != 2), rtol=1e-9)


def test_cost_terms():
    w = C.CostWeights(v_des=0.8, peak_torque=60.0)
    assert C.friction_ratio(np.array([3.0]), np.array([10.0]))[0] == pytest.approx(0.3)
    assert C.friction_ratio(np.array([3.0]), np.array([1e-6]))[0] == C.MU_CAP
    assert C.friction_ratio(np.array([0.0]), np.array([-5.0]))[0] == C.MU_CAP   # pulling
    imp = np.zeros((2, W.IMPACT_SIZE))
    imp[:, W.I_TIME] = (0.5, 1.0)
    imp[:, W.I_LENGTH] = (0.3, 0.4)
    assert C.last_step_speed(imp, 2) == pytest.approx(0.8)
    assert C.terminal_cost(imp, 2, w) == pytest.approx(0.0)
    imp[1, W.I_LENGTH] = 0.3                      # 0.6 m/s: slower, A = 5e6
    assert C.terminal_cost(imp, 2, w) == pytest.approx(5e6 * 0.04)
    imp[1, W.I_LENGTH] = 0.5                      # 1.0 m/s: faster, A = 5e4
    assert C.terminal_cost(imp, 2, w) == pytest.approx(5e4 * 0.04)
    assert C.terminal_cost(imp, 0, w) == pytest.approx(5e6 * 0.64)
    imp[:, W.I_POST_FN] = 100.0                   # the stance foot just after: no friction needed
    # one strike: friction 0.7 (> 0.5), no lift-off, CR > 0, δ² > 1
    imp[0, [W.I_FT, W.I_FN, W.I_VN, W.I_CR, W.I_DELTA2, W.I_V_MINUS]] = (7.0, 10.0, -0.02, 5.0, 1.5, -3.0)
    imp[1, [W.I_FT, W.I_FN, W.I_VN, W.I_CR, W.I_DELTA2, W.I_V_MINUS]] = (1.0, 10.0, 0.2, -5.0, 0.5, -4.0)
    r = C.impact_terms(imp, w)
    np.testing.assert_allclose(C.impact_terms(imp[None], w)[0], r)
    assert r[0] == pytest.approx(15000 * 0.2 + 1.5e6 * 0.03 + 100 * 5 + 100 * 1.5)
    assert r[1] == pytest.approx(100 * 1.0)        # only the fixed-point term |−4 − (−3)|
    # the instant after the strike: 80 N·m asked of one joint, stance friction 0.6
    imp[1, [W.I_POST_U, W.I_POST_FT]] = (-80.0, 60.0)
    assert C.impact_terms(imp, w)[1] == pytest.approx(100 + 100 * 20 + 1500 * 0.1)


def test_running_costs_fill_after_a_failure():
    w = C.CostWeights(v_des=0.8, peak_torque=60.0)
    steps = 10
    states = np.zeros((steps + 1, 10))
    states[:, 2] = -0.01                            # a knee bent backwards: 1e5 × 0.01
    samples = np.zeros((steps, W.SAMPLE_SIZE))
    samples[:, W.S_FN] = 100.0
    samples[:, W.S_U] = 70.0                        # 10 N·m over pick_des: 100 × 10
    samples[:, W.S_ZDD] = -3.0                      # 2|z̈|
    impacts = np.zeros((1, 2, W.IMPACT_SIZE))
    impacts[0, 0, [W.I_SAMPLE, W.I_FN, W.I_VN, W.I_CR, W.I_DELTA2, W.I_POST_FN]] = (2, 10.0, 0.2, -1.0, 0.5, 50.0)
    impacts[0, 1, W.I_CR] = 1e9                     # a second record the walk did not fill
    Q = C.running_costs(states[None], samples[None], impacts, [4], [1], w, steps)[0]
    np.testing.assert_allclose(Q[[0, 1, 3]], 1e3 + 1e3 + 6.0)
    np.testing.assert_allclose(Q[2], 1e3 + 1e3 + 6.0)          # a clean strike costs nothing
    np.testing.assert_array_equal(Q[4:], C.FILL)
    impacts[0, 0, W.I_CR] = 2.0                     # CR > 0: 100 CR on the strike's sample
    Q = C.running_costs(states[None], samples[None], impacts, [4], [1], w, steps)[0]
    np.testing.assert_allclose(Q[2], 1e3 + 1e3 + 6.0 + 200.0)


def test_non_finite_records_cost_the_fill():
    w = C.CostWeights(v_des=0.8, peak_torque=60.0)
    steps = 4
    states = np.zeros((1, steps + 1, 10))
    samples = np.zeros((1, steps, W.SAMPLE_SIZE))
    samples[..., W.S_FN] = 100.0
    samples[0, 1, W.S_FT] = np.nan                  # NaN force: μ is NaN, not the cap
    samples[0, 2, W.S_U] = np.inf
    impacts = np.zeros((1, 2, W.IMPACT_SIZE))
    impacts[0, :, W.I_SAMPLE] = (0, 3)
    impacts[0, :, W.I_FN] = impacts[0, :, W.I_POST_FN] = 10.0
    impacts[0, :, W.I_VN] = 0.2
    impacts[0, 0, W.I_V_MINUS] = np.nan             # the next strike's fixed-point term
    Q = C.running_costs(states, samples, impacts, [steps], [2], w, steps)[0]
    np.testing.assert_array_equal(Q, [0.0, C.FILL, C.FILL, C.FILL])
    np.testing.assert_array_equal(C.impact_terms(impacts, w)[0], [0.0, C.FILL])
    assert np.isnan(C.friction_ratio(np.array([np.nan]), np.array([1.0]))[0])


def test_model_errors_change_only_the_controller():
    s = Settings(scenario="force_-30_-100", model_error="ME2")
    plant, model = plant_params(s), controller_params(s)
    np.testing.assert_allclose(plant[22:24], (-30.0, -100.0))
    np.testing.assert_allclose(model[22:24], (-30.0, -100.0))
    np.testing.assert_allclose(model[:12] / plant[:12],
                               1 + np.array([0.4, 0.4, -0.4, -0.4, -0.4, -0.4, 0.01, 0.01, 0.01,
                                             -0.1, 0.1, -0.1]))
    np.testing.assert_array_equal(plant[:12], [12, 6.8, 3.2, 1.33, 0.47, 0.2, 0.63, 0.4, 0.4, 0.24, 0.11, 0.24])


def test_simplified_update_weighs_whole_rollouts():
    """Remark 7.3's PI²: P_k from each rollout's total cost, δΘ = Σ_k P_k ε_k."""
    rng = np.random.default_rng(2)
    K, N, L1 = 6, 15, 7
    eps = rng.normal(0, 0.05, (K, 4, L1))
    Q = rng.uniform(0, 1e4, (K, N))
    phi = rng.uniform(0, 1e5, K)
    total = Q.sum(axis=1) + phi
    e = np.exp(-10 * (total - total.min()) / (total.max() - total.min()))
    expected = sum(e[k] / e.sum() * eps[k] for k in range(K))
    np.testing.assert_allclose(simplified_update(eps, Q, phi), expected, rtol=1e-12)
    # Table 1 differs: it projects the noise onto g̃ and weighs costs-to-go per time
    gt = rng.normal(0, 100, (K, N, L1))
    assert not np.allclose(update(np.zeros((4, L1)), eps, gt, Q, phi, np.ones(4)), expected)


def test_the_update_rule_is_chosen_by_the_settings():
    base = dict(scenario="flat", updates=3, rollouts=3, steps=40, seed=7, test_steps=0)
    table1, simple = learn(Settings(**base)), learn(Settings(**base, update_rule="simplified"))
    np.testing.assert_array_equal(table1.thetas[0], simple.thetas[0])
    assert not np.allclose(table1.thetas[-1], simple.thetas[-1])
    assert summary(simple)["update_rule"] == "simplified"
    with pytest.raises(ValueError, match="'update_rule' must be one of"):
        Settings(update_rule="pi3")
    with pytest.raises(ValueError, match="'update_rule' must be one of"):
        settings_from_spec({"update_rule": "pi3"})


def test_the_learned_gait_is_the_last_or_the_cheapest_theta():
    """"best" tests the Θ of the cheapest noiseless rollout (the one Remark 5.4 took x0 from),
    "final" the last; the learning itself is the same."""
    base = dict(scenario="flat", updates=12, rollouts=3, steps=60, seed=5, test_steps=1)
    final, best = learn(Settings(**base)), learn(Settings(**base, learned_gait="best"))
    np.testing.assert_array_equal(final.thetas, best.thetas)
    assert final.gait_update == 12 and best.gait_update == best.best_update < 12
    np.testing.assert_array_equal(best.gait, best.thetas[best.best_update])
    learning.test_learned(final), learning.test_learned(best)
    same = ("steps_walked", "outcome", "peak_torque", "mu_req")
    for result, theta in ((best, best.thetas[best.best_update]), (final, final.thetas[-1])):
        alone = learning.test_walk(result.settings, theta, result.x0)[0]
        assert [result.test[k] for k in same] == [alone[k] for k in same]
    out = summary(best)
    assert (out["learned_gait"], out["gait_update"]) == ("best", best.best_update)
    assert out["cost_gait"] == best.best_cost <= best.curve[best.best_update] < best.curve[-1]
    # found by probing (2026-12-19): cost_best was the curve's minimum, another update's cost
    # from another x0 than the best Θ's
    assert summary(final)["cost_best"] == out["cost_best"] == best.best_cost
    assert summary(final)["cost_gait"] == final.curve[-1]
    with pytest.raises(ValueError, match="'learned_gait' must be one of"):
        settings_from_spec({"learned_gait": "median"})


def test_passing_takes_the_cheapest_theta_whose_test_walk_passes():
    """Four Θs of a learned G7 (slope −18°), cheapest first: two walk 2 strikes and one 22,
    then one walks the 30 asked; the search stops at that one."""
    data = json.loads((pathlib.Path(__file__).parent / "data" / "pi2_g7_candidates.json").read_text())
    settings = Settings(scenario="slope_-18", updates=3, test_steps=30, learned_gait="passing")
    thetas, x0 = np.asarray(data["thetas"]), np.asarray(data["x0"])
    result = learning.LearningResult(settings, thetas, np.zeros(4), np.zeros((3, 10)), np.zeros(3),
                                     x0, 0, 0.0, 0.0)
    costs = learning.noiseless_costs(settings, thetas, x0)
    walked = [learning.test_walk(settings, t, x0)[0]["steps_walked"] for t in thetas]
    order = list(np.argsort(costs))
    assert [walked[u] for u in order] == [2, 22, 2, 30]
    found = learning.cheapest_passing(result)
    assert (found.update, found.tested) == (order[3], 4)
    assert found.cost == costs[order[3]]
    result.passing = found
    assert result.gait_update == order[3] and result.gait_cost == found.cost

    def stop_at_ask(n):
        asked = []

        def should_stop():
            asked.append(1)
            return len(asked) == n
        return should_stop
    # asked once for the costing (one chunk of K = 10 walks), then before each test walk
    with pytest.raises(learning.LearningStopped, match=r"while testing their gaits \(2 of 4 tested\)"):
        learning.cheapest_passing(result, stop_at_ask(4))
    # found by probing (2026-12-25): the costing of every Θ heard no cancel, and walked 256
    # at a time where the memory check counts an update's K
    pairs = dataclasses.replace(settings, rollouts=2)
    np.testing.assert_array_equal(learning.noiseless_costs(pairs, thetas, x0), costs)
    result.settings = pairs
    with pytest.raises(learning.LearningStopped, match=r"while costing their gaits \(2 of 4 walked\)"):
        learning.cheapest_passing(result, stop_at_ask(2))


def test_a_slip_just_after_a_strike_adds_no_sample_and_fails_the_test():
    """Found by probing (2026-12-25): a stance foot that slipped just after a strike ended the
    walk as a failing sample would, so its records took one more, never filled, sample row,
    whose zero force read as μ 200; and ``passes`` took a walk whose last strike failed."""
    data = json.loads((pathlib.Path(__file__).parent / "data" / "pi2_g7_candidates.json").read_text())
    x0 = np.asarray(data["x0"])
    theta = np.asarray(data["thetas"][0])
    theta = theta + np.random.default_rng(0).standard_normal(theta.shape) * 0.01
    settings = Settings(scenario="slope_-18", test_steps=1)
    # μ 0.668 holds every sample and the strike; the new stance foot needs 0.671 just after it
    w = learning.walk_all(settings, learning.make_ctrl(settings, theta, learning.TEST_LIMIT)[None],
                          x0, learning.plant_params(settings), 400, 5, settings.test_impact_dt, 0.668)
    done, n_imp, outcome = w.done[0]
    assert (n_imp, outcome) == (1, W.POST_STRIKE_SLIP)
    rows = W.recorded(done, outcome)
    assert rows == done and np.all(w.samples[0, :rows, W.S_FN] > 0)
    stats = gait_statistics(settings, w)
    post = w.impacts[0, 0]
    assert stats["mu_req"] == C.friction_ratio(post[W.I_POST_FT:W.I_POST_FT + 1],
                                               post[W.I_POST_FN:W.I_POST_FN + 1])[0] > 0.668
    assert stats["steps_walked"] == 1 and stats["nec4"] and stats["nec5"]
    assert not learning.passes(stats, 1)
    assert stats["outcome"] == "new stance foot slipped or lifted just after a strike"
    arrays = walk_artifacts(w, settings.dt, "t_")
    assert len(arrays["t_torques"][0]) == len(arrays["t_contact_forces"][0]) == rows
    # every impact field but the counts has its unit (found by probing, 2026-12-25: none had)
    field = arrays["t_impacts"][1][1]
    units = dict(zip(field["labels"], field["units"]))
    assert [c for c, u in units.items() if not u] == ["sample", "delta_zero_sq"]
    assert (units["time"], units["impulse_normal"], units["post_u1"], units["post_x6"]) == \
        ("s", "N*s", "N*m", "rad/s")


def test_the_starting_theta_is_the_best_when_no_update_beats_it():
    """Found by probing (2026-12-25): ``best_update`` and learned_gait "best" never weighed
    update 0, so a continuation whose noisy updates were all worse tested a costlier Θ than
    the one it started from."""
    base = dict(scenario="flat", updates=12, rollouts=3, steps=60, seed=5, test_steps=0)
    first = learn(Settings(**base, learned_gait="best"))
    on = learn(Settings(**{**base, "updates": 2}, learned_gait="best", theta=first.gait,
                        x0=first.x0, rho_init=0.5, rho_final=0.5))
    assert on.curve[1:].min() > on.curve[0]          # the noise made every update worse
    assert on.best_update == on.gait_update == 0 and on.best_cost == on.curve[0]
    np.testing.assert_array_equal(on.gait, first.gait)
    assert summary(on)["cost_best"] == summary(on)["cost_gait"] == on.curve[0]


def test_the_recipe_ranks_restarts_whose_gait_passed_first():
    from core.experiments import anjidani2017

    def fake(cost, passed):
        settings = Settings(test_steps=1, learned_gait="passing")
        r = learning.LearningResult(settings, np.zeros((2, 4, 4)), np.array([9.0, cost]),
                                    np.zeros((1, 2)), np.zeros(1), np.zeros(10), 1, 0.0, cost)
        r.passing = learning.Passing(1 if passed else None, cost if passed else math.nan, 1)
        return r

    results = [fake(5.0, False), fake(7.0, True), fake(6.0, True)]
    assert min(results, key=anjidani2017._rank) is results[2]
    ranked = sorted(results, key=anjidani2017._rank)
    assert [next(i for i, x in enumerate(results) if x is r) for r in ranked] == [2, 1, 0]


def test_passing_falls_back_to_the_cheapest_theta_and_needs_a_test():
    """A short learning from eq. (A.1) has no Θ that walks the test: the gait is the cheapest,
    and the summary says none passed."""
    result = learn(Settings(scenario="flat", updates=6, rollouts=3, steps=60, seed=1,
                            test_steps=1, learned_gait="passing"))
    assert result.passing.update is None and result.passing.tested == 7
    assert result.gait_update == result.best_update and result.gait_cost == result.best_cost
    costs = learning.noiseless_costs(result.settings, result.thetas, result.x0)
    assert costs[result.best_update] == result.best_cost == costs.min()
    assert summary(result)["passing"]["found"] is False
    with pytest.raises(ValueError, match="needs a test walk"):
        settings_from_spec({"learned_gait": "passing", "test_steps": 0})


def test_a_continuation_starts_from_the_gait_or_from_an_older_jobs_last_theta():
    thetas, gait, x0 = np.arange(24.0).reshape(3, 2, 4), np.full((2, 4), 7.0), np.ones(10)
    assert continuation_names({"theta", "gait", "x0", "rho"}) == ["gait", "x0"]
    assert continuation_names({"theta", "x0"}) == ["theta", "x0"]
    np.testing.assert_array_equal(continuation({"gait": gait, "theta": thetas, "x0": x0})["theta"], gait)
    np.testing.assert_array_equal(continuation({"theta": thetas, "x0": x0})["theta"], thetas[-1])
    with pytest.raises(ValueError, match=r"'theta' artifact has shape \(0, 2, 4\)"):
        continuation({"theta": thetas[:0], "x0": x0})


def test_the_memory_checks_count_what_the_learnings_keep():
    # found by probing (2026-12-19): the checks counted one update's walks, while a learning
    # keeps Θ and the costs of every update, and the recipe keeps every restart's learning
    from core.experiments import anjidani2017

    one, many = (settings_from_spec({"updates": u, "rollouts": 1000}) for u in (1, 100_000))
    kept = result_bytes(many) - result_bytes(one)
    assert kept == 99_999 * (4 * 7 + 1 + 1001) * 8      # Θ (4 × 7), curve; costs, ρ
    assert record_bytes(many) - record_bytes(one) == kept
    recipe = {"scenarios": ["G1", "G3"], "average_gait": "none", "updates": 100_000}
    by_restarts = [anjidani2017.memory(anjidani2017.EXPERIMENT.validate({**recipe, "restarts": r}))
                   for r in (1, 2)]
    flat, force = (result_bytes(settings_from_spec({"scenario": s, "updates": 100_000}))
                   for s in ("flat", "force_-30_-100"))
    assert by_restarts[1] - by_restarts[0] == flat + force
    # the mean curve's seeds are learned apart from restarts that start from another gait
    # (G4 twin: from G3's gait), and alongside restarts from eq. (A.1) only where they differ
    curve = {"scenarios": ["G3", "G4"], "updates": 100_000, "restarts": 2, "average_gait": "G4",
             "average_seeds": 3}
    twin, from_a1 = (anjidani2017.memory(anjidani2017.EXPERIMENT.validate(
        {**curve, "error_gaits_from": source})) for source in ("twin", "eq_A1"))
    g4 = result_bytes(settings_from_spec({"scenario": "force_-30_-100", "model_error": "ME2",
                                          "updates": 100_000}))
    assert twin - from_a1 == 2 * g4        # 2 + 3 of G4's learnings kept against max(2, 3)


def test_spec_checks_name_the_field():
    for spec, field in (({"scenario": "moon"}, "scenario"), ({"model_error": "ME9"}, "model error"),
                        ({"theta": [[1, 2, 3]] * 3}, "theta"), ({"rho_init": -0.1}, "rho_init"),
                        ({"updates": 0}, "updates"), ({"x0": [0] * 9}, "x0"),
                        ({"degree": 3, "theta": [[1] * 7] * 4}, "degree"),
                        ({"impact_dt": 0.1}, "impact_dt"), ({"seed": -1}, "seed"),
                        ({"updates": float("nan")}, "updates")):
        with pytest.raises(ValueError, match=field):
            settings_from_spec(spec)
    # a continuation's Θ is the earlier job's: the message says so (the user gave no 'theta')
    with pytest.raises(ValueError, match=r"'degree' 8 does not match 'theta' \(5 coefficients "
                                         r"per joint\) \(it is job j's"):
        settings_from_spec({"degree": 8, "continue_from": "j"},
                           inputs={"theta": np.ones((4, 5)), "x0": np.arange(10.0)})
    s = settings_from_spec({}, inputs={"theta": np.ones((4, 5)), "x0": np.arange(10.0)})
    np.testing.assert_array_equal(s.initial_theta(), np.ones((4, 5)))
    np.testing.assert_array_equal(s.initial_state(), np.arange(10.0))


def test_rho_schedule_and_the_flat_scenarios_seven_coefficients():
    s = Settings(scenario="flat")
    assert s.rho(0) == 0.002 and s.rho(500) == pytest.approx(0.5 * (0.002 + 1e-4))
    assert s.rho(1000) == s.rho(1499) == 1e-4
    assert s.initial_theta().shape == (4, 7)
    assert Settings(scenario="slope_18").initial_theta().shape == (4, 4)


def test_a_short_learning_run_is_reproducible():
    s = Settings(scenario="flat", updates=4, rollouts=3, steps=40, seed=7)
    a, b = learn(s), learn(s)
    assert a.thetas.shape == (5, 4, 7) and a.rollout_costs.shape == (4, 3)
    np.testing.assert_array_equal(a.thetas, b.thetas)
    np.testing.assert_array_equal(a.curve, b.curve)
    assert np.all(np.isfinite(a.curve)) and not np.array_equal(a.thetas[0], a.thetas[-1])
    out = summary(a)
    assert out["gait"] == "G1" and out["updates"] == 4
    arrays = result_artifacts(a)
    assert arrays["theta"][0].shape == (5, 4, 7) and arrays["learning_curve"][0].shape == (5,)
    assert arrays["gait"][1][0]["units"] == ["rad"] * 4
    assert arrays["x0"][1][0]["units"] == ["rad"] * 5 + ["rad/s"] * 5
    # row k of both is update k + 1's, where theta's and the curve's row k is Θ[k]'s
    assert arrays["rollout_costs"][2] == arrays["rho"][2] == {"first_update": 1}


def test_gait_statistics_count_the_instant_after_each_strike():
    s = Settings(scenario="flat")
    w = Walks.empty(1, 10, 2)
    w.done[0] = (10, 1, W.RAN)
    w.samples[0, :, W.S_U] = 50.0
    w.samples[0, :, W.S_FT], w.samples[0, :, W.S_FN] = 10.0, 100.0
    w.impacts[0, 0, [W.I_TIME, W.I_LENGTH, W.I_FT, W.I_FN]] = (0.05, 0.04, 1.0, 10.0)
    w.impacts[0, 0, [W.I_POST_U, W.I_POST_FT, W.I_POST_FN]] = (-300.0, 40.0, 100.0)
    stats = gait_statistics(s, w)
    assert stats["peak_torque"] == 300.0 and stats["mu_req"] == pytest.approx(0.4)
    assert stats["speed_last_step"] == pytest.approx(0.8) and stats["steps_walked"] == 1


def test_the_recipe_tests_each_gaits_cheapest_restart():
    from core.experiments import anjidani2017
    values = {"scenarios": ["G1"], "seed": 3, "restarts": 3, "updates": 2, "rollouts": 2,
              "test_steps": 1, "average_gait": "G1", "average_seeds": 2}
    result = anjidani2017.run(anjidani2017.EXPERIMENT.validate(values))
    gait = result.summary["gaits"]["G1"]
    costs = {int(k): v for k, v in gait["restart_costs"].items()}
    assert sorted(costs) == [3, 4, 5] and len(set(costs.values())) == 3
    assert gait["seed"] == min(costs, key=costs.get) and gait["cost_gait"] == costs[gait["seed"]]
    assert gait["cost_final"] == gait["cost_gait"] and gait["gait_update"] == 2   # "final"
    # the same learning, run alone, is the one tested
    alone = learn(Settings(scenario="flat", updates=2, rollouts=2, seed=gait["seed"]))
    np.testing.assert_array_equal(result.artifacts["G1_theta"][0], alone.thetas)
    assert result.summary["learning_curve_mean"]["seeds"] == 2
    assert result.summary["update_rule"] == "table1"
    with pytest.raises(ValueError, match="restarts"):
        anjidani2017.EXPERIMENT.validate({**values, "restarts": 0})
    with pytest.raises(ValueError, match="update_rule"):
        anjidani2017.EXPERIMENT.validate({**values, "update_rule": "pi3"})
    with pytest.raises(ValueError, match="learned_gait"):
        anjidani2017.EXPERIMENT.validate({**values, "learned_gait": "median"})


def test_the_recipe_can_learn_a_model_error_gait_on_from_its_error_free_twin():
    """error_gaits_from "twin": G8 (−18°, ME3) starts from G7's tested gait and x0; the
    averaged learning curve still starts from eq. (A.1)."""
    from core.experiments import anjidani2017
    values = {"scenarios": ["G8", "G7"], "seed": 0, "restarts": 2, "updates": 2, "rollouts": 2,
              "test_steps": 1, "learned_gait": "best", "error_gaits_from": "twin",
              "average_gait": "G8", "average_seeds": 1}
    result = anjidani2017.run(anjidani2017.EXPERIMENT.validate(values))
    g7, g8 = result.summary["gaits"]["G7"], result.summary["gaits"]["G8"]
    assert (g7["continued_from"], g8["continued_from"]) == (None, "G7")
    np.testing.assert_array_equal(result.artifacts["G8_theta"][0][0], result.artifacts["G7_gait"][0])
    np.testing.assert_array_equal(result.artifacts["G8_theta"][0][0],
                                  result.artifacts["G7_theta"][0][g7["gait_update"]])
    alone = learn(Settings(scenario="slope_-18", model_error="ME3", updates=2, rollouts=2, seed=0))
    np.testing.assert_array_equal(result.artifacts["G8_learning_curves"][0][0], alone.curve)
    with pytest.raises(ValueError, match="add G7 to 'scenarios'"):
        anjidani2017.EXPERIMENT.validate({**values, "scenarios": ["G8"]})
    with pytest.raises(ValueError, match="error_gaits_from"):
        anjidani2017.EXPERIMENT.validate({**values, "error_gaits_from": "G1"})


def test_the_rollout_weights_use_the_c_librarys_exp():
    """NumPy's vectorised exp (on AVX-512 CPUs) rounds some values differently from the C
    library's, and the learning turns such last bits into different gaits: the weights must be
    the C library's exp to the last bit on every machine."""
    S = np.random.default_rng(3).random((10, 300)) * 1e5
    lo, hi = S.min(axis=0), S.max(axis=0)
    e = np.array([[math.exp(-10.0 * (S[k, t] - lo[t]) / (hi[t] - lo[t])) for t in range(300)]
                  for k in range(10)])
    np.testing.assert_array_equal(probabilities(S), e / e.sum(axis=0))

