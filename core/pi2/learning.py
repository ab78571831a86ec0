"""PI²-WG learning of RABBIT gaits (Anjidani et al. 2017, Table 1 and Sec. 7.1) and the test phase.

Each update walks K noisy gaits Θ + ε_k (ε_k constant along the rollout, σ_d² = share_d ρ) in
parallel from the current x0, scores them with the Sec. 7.1 cost, moves Θ by the PI²-WG
update (or, with ``update_rule="simplified"``, the simplified PI² of Remark 7.3) and walks the
noiseless gait once for the learning curve. When that noiseless cost is the lowest so far and
the walk did not fail, x0 becomes the state just after its last strike (Remark 5.4). ρ falls linearly from ρ_init to ρ_final over the first ``decay_updates``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from core.dp.problem import SolveCancelled
from core.models.base import counted
from core.models.rabbit import hzd, params
from core.models.rabbit import walk as W
from core.models.rabbit.bezier import elevate
from core.models.rabbit.params import DEFAULTS
from core.pi2 import scenarios as S
from core.pi2.cost import (CostWeights, friction_ratio, last_step_speed, running_costs,
                           terminal_cost)
from core.pi2.update import simplified_update, update

HIP_MIN = 0.5         # m above the ground: below it the robot has fallen
TEST_LIMIT = 150.0    # N·m, the test phase's saturation
TEST_SECONDS_PER_STEP = 3.0
UPDATE_RULES = ("table1", "simplified")
LEARNED_GAITS = ("final", "best", "passing")   # which Θ of a learning is its gait


class LearningStopped(SolveCancelled):
    """``should_stop`` asked the learning to end (a cancellation, like any solve's)."""


@dataclass(frozen=True)
class Settings:
    scenario: str = "flat"
    model_error: str | None = None
    updates: int = 1500
    rollouts: int = 10
    steps: int = 300
    dt: float = 0.01
    impact_dt: float = 0.001
    test_impact_dt: float = 1e-4
    rho_init: float | None = None
    rho_final: float = 1e-4
    decay_updates: int = 1000
    v_des: float | None = None
    degree: int | None = None
    theta: np.ndarray | None = None
    x0: np.ndarray | None = None
    seed: int = 0
    test_steps: int = 100
    control_cost: float = 0.0          # λ of the eq. (5.3) control-cost term; 0 leaves it out
    update_rule: str = "table1"        # "table1": PI²-WG; "simplified": Remark 7.3's PI²
    learned_gait: str = "final"        # "final": the last Θ; "best": the cheapest noiseless one;
                                       # "passing": the cheapest one that passes the test phase
    kp: float = 500.0
    kd: float = 50.0

    def __post_init__(self):
        if self.update_rule not in UPDATE_RULES:
            raise ValueError(f"'update_rule' must be one of {list(UPDATE_RULES)} "
                             f"(got {self.update_rule!r})")
        if self.learned_gait not in LEARNED_GAITS:
            raise ValueError(f"'learned_gait' must be one of {list(LEARNED_GAITS)} "
                             f"(got {self.learned_gait!r})")
        if self.learned_gait == "passing" and self.test_steps < 1:
            raise ValueError("'learned_gait' \"passing\" needs a test walk ('test_steps' >= 1)")

    @property
    def env(self) -> S.Scenario:
        return S.scenario(self.scenario)

    def rho(self, update: int) -> float:
        r0 = self.env.rho_init if self.rho_init is None else self.rho_init
        if update >= self.decay_updates:
            return self.rho_final
        return r0 + (self.rho_final - r0) * update / self.decay_updates

    def weights(self) -> CostWeights:
        env = self.env
        return CostWeights(v_des=env.v_des if self.v_des is None else self.v_des,
                           mu_des=env.mu_des, peak_torque=env.peak_torque)

    def initial_theta(self) -> np.ndarray:
        if self.theta is not None:
            return np.asarray(self.theta, dtype=np.float64)
        degree = self.env.degree if self.degree is None else self.degree
        return elevate(S.INITIAL_THETA, degree)

    def initial_state(self) -> np.ndarray:
        return S.INITIAL_STATE.copy() if self.x0 is None else np.asarray(self.x0, np.float64)


def max_impacts(settings: Settings) -> int:
    """Strike records a learning rollout keeps room for (steps last 0.2 s or more)."""
    return max(4, int(settings.steps * settings.dt / 0.2) + 2)


def plant_params(settings: Settings) -> np.ndarray:
    env = settings.env
    return params(slope=np.deg2rad(env.slope_deg), external_force=env.force)


def controller_params(settings: Settings) -> np.ndarray:
    """The controller's model: the plant with Table A.2's relative errors, if any."""
    error = S.model_error(settings.model_error)
    env = settings.env
    base = {"slope": np.deg2rad(env.slope_deg), "external_force": env.force}
    if error is None:
        return params(**base)
    links = ("torso", "femur", "tibia")
    scaled = {key: tuple(DEFAULTS[key][i] * (1.0 + error[link][col]) for i, link in enumerate(links))
              for col, key in enumerate(("masses", "inertias", "lengths", "coms"))}
    return params(**base, **scaled)


def make_ctrl(settings: Settings, theta: np.ndarray, torque_limit=np.inf) -> np.ndarray:
    return hzd.pack(theta, S.Z_PLUS, S.Z_MINUS, controller_params(settings),
                    settings.model_error is None, settings.kp, settings.kd, torque_limit)


def make_ctrls(template: np.ndarray, thetas: np.ndarray) -> np.ndarray:
    """``template`` (a ``make_ctrl`` vector) with each of ``thetas`` (K, 4, L+1) in it."""
    ctrls = np.tile(template, (len(thetas), 1))
    ctrls[:, hzd.THETA:] = thetas.reshape(len(thetas), -1)
    return ctrls


@dataclass
class Walks:
    """The records of K walks (see ``core.models.rabbit.walk``)."""

    states: np.ndarray
    samples: np.ndarray
    impacts: np.ndarray
    done: np.ndarray            # (K, 3): samples done, impacts, outcome

    @classmethod
    def empty(cls, k, steps, max_impacts):
        return cls(np.zeros((k, steps + 1, 10)), np.zeros((k, steps, W.SAMPLE_SIZE)),
                   np.zeros((k, max_impacts, W.IMPACT_SIZE)), np.zeros((k, 3), dtype=np.int64))


def walk_all(settings: Settings, ctrls: np.ndarray, x0: np.ndarray, p: np.ndarray, steps: int,
             max_impacts: int, impact_dt: float, mu: float) -> Walks:
    w = Walks.empty(len(ctrls), steps, max_impacts)
    W.walk_batch(x0, ctrls, p, settings.dt, impact_dt, mu, HIP_MIN, max_impacts, w.states,
                 w.samples, w.impacts, w.done)
    return w


def rollout_costs(walks: Walks, weights: CostWeights, steps: int):
    """Q (K, steps) and φ (K,) of every walk."""
    Q = running_costs(walks.states, walks.samples, walks.impacts, walks.done[:, 0],
                      walks.done[:, 1], weights, steps)
    phi = np.array([terminal_cost(walks.impacts[k], walks.done[k, 1], weights)
                    for k in range(len(walks.done))])
    return Q, phi


@dataclass
class LearningResult:
    settings: Settings
    thetas: np.ndarray                 # (updates + 1, 4, L + 1)
    curve: np.ndarray                  # noiseless rollout cost after each update (updates + 1,)
    rollout_costs: np.ndarray          # (updates, K) total costs of the noisy rollouts
    rho: np.ndarray                    # (updates,)
    x0: np.ndarray                     # the final start state
    best_update: int
    wall_s: float
    best_cost: float                   # the noiseless cost of thetas[best_update] from x0
    test: dict = field(default_factory=dict)
    passing: "Passing | None" = None   # learned_gait "passing": the search's outcome

    @property
    def gait_update(self) -> int:
        """The update whose Θ is the learned gait: the last, or (``learned_gait`` "best") the
        one with the cheapest noiseless rollout, whose walk Remark 5.4 took x0 from, or
        ("passing") the cheapest that passes the test phase, else the cheapest."""
        if self.settings.learned_gait == "final":
            return len(self.curve) - 1
        if self.passing is not None and self.passing.update is not None:
            return self.passing.update
        return self.best_update

    @property
    def gait(self) -> np.ndarray:
        return self.thetas[self.gait_update]

    @property
    def gait_cost(self) -> float:
        """The gait's noiseless cost from the final x0 (the best's is the lowest of the
        learning: Remark 5.4 moved x0 only where that lowered it)."""
        if self.passing is not None and self.passing.update is not None:
            return self.passing.cost
        last = len(self.curve) - 1
        if self.settings.learned_gait == "final" and self.best_update != last:
            return float(self.curve[-1])    # x0 last moved before the last update's walk
        return float(self.best_cost)


@dataclass(frozen=True)
class Passing:
    """The search of ``learned_gait`` "passing": every Θ of the learning, walked noiselessly from
    the final x0 and taken in order of that cost, is tested until one passes."""

    update: int | None     # the cheapest Θ that passes; None: none does
    cost: float            # its noiseless cost from x0
    tested: int            # test walks the search ran
    wall_s: float = 0.0


def passes(stats: dict, test_steps: int) -> bool:
    """A test walk passes when it walks every strike asked of it with NEC4 and NEC5 met, and
    the last of them did not fail."""
    return (stats["steps_walked"] >= test_steps and stats["outcome"] == W.OUTCOMES[W.RAN]
            and stats["nec4"] and stats["nec5"])


def noiseless_costs(settings: Settings, thetas: np.ndarray, x0: np.ndarray,
                    should_stop: Callable[[], bool] | None = None):
    """The noiseless learning-phase cost of each of ``thetas`` (n, 4, L+1) from ``x0``, walked
    K at a time: an update's walks are what the memory check counts, and ``should_stop()``
    is asked between them."""
    template, p, weights = make_ctrl(settings, thetas[0]), plant_params(settings), settings.weights()
    out, chunk = [], settings.rollouts
    for lo in range(0, len(thetas), chunk):
        if should_stop is not None and should_stop():
            raise LearningStopped(f"cancelled after {counted(settings.updates, 'update')}, while "
                                  f"costing their gaits ({lo} of {len(thetas)} walked)")
        w = walk_all(settings, make_ctrls(template, thetas[lo:lo + chunk]), x0, p, settings.steps,
                     max_impacts(settings), settings.impact_dt, np.inf)
        Q, phi = rollout_costs(w, weights, settings.steps)
        out.append(Q.sum(axis=1) + phi)
    return np.concatenate(out)


def cheapest_passing(result: LearningResult,
                     should_stop: Callable[[], bool] | None = None) -> Passing:
    """Test a learning's Θs from its final x0, cheapest first, until one passes the test phase.
    ``should_stop()`` is asked while they are costed and before each test walk: the search
    can take longer than the learning."""
    settings, start = result.settings, time.perf_counter()
    costs = noiseless_costs(settings, result.thetas, result.x0, should_stop)
    for n, u in enumerate(np.argsort(costs, kind="stable")):
        if should_stop is not None and should_stop():
            raise LearningStopped(f"cancelled after {counted(settings.updates, 'update')}, while testing "
                                  f"their gaits ({n} of {len(costs)} tested)")
        stats, _ = test_walk(settings, result.thetas[u], result.x0)
        if passes(stats, settings.test_steps):
            return Passing(int(u), float(costs[u]), n + 1, time.perf_counter() - start)
    return Passing(None, float("nan"), len(costs), time.perf_counter() - start)


def better_start(w: Walks, x0: np.ndarray, cost: float, cost_from: Callable):
    """Remark 5.4: the state just after the last strike of a walk that did not fail, if the
    same gait started there costs no more than from ``x0``; (start, its cost)."""
    done, n_imp, outcome = w.done[0]
    if outcome != W.RAN or n_imp == 0:
        return x0, cost
    candidate = w.impacts[0, n_imp - 1, W.I_POST:W.I_POST + 10].copy()
    c = cost_from(candidate)
    return (candidate, c) if c <= cost else (x0, cost)


def parameter_step(settings: Settings, theta, walks: Walks, ctrls, eps, Q, phi, sigma2):
    """δΘ by the settings' update rule: Table 1's PI²-WG, or Remark 7.3's simplified PI²."""
    if settings.update_rule == "simplified":
        return simplified_update(eps, Q, phi)
    gt = np.empty((len(eps), Q.shape[1], theta.shape[1]))
    hzd.transitions(walks.states, walks.done, ctrls, gt)
    return update(theta, eps, gt, Q, phi, sigma2, settings.control_cost)


def learn(settings: Settings, progress: Callable | None = None,
          should_stop: Callable[[], bool] | None = None) -> LearningResult:
    """Run the PI²-WG updates; ``progress(update, cost, rho)`` after each."""
    rng = np.random.default_rng(settings.seed)
    theta = settings.initial_theta()
    x0 = settings.initial_state()
    p = plant_params(settings)
    weights = settings.weights()
    K, N = settings.rollouts, settings.steps
    n_impacts = max_impacts(settings)
    thetas, curve, costs, rhos = [theta.copy()], [], [], []
    best = np.inf
    best_update = 0

    template = make_ctrl(settings, theta)

    def noiseless(theta, x0):
        w = walk_all(settings, make_ctrls(template, theta[None]), x0, p, N, n_impacts,
                     settings.impact_dt, np.inf)
        Q, phi = rollout_costs(w, weights, N)
        return float(Q.sum() + phi[0]), w

    start = time.perf_counter()
    c, w0 = noiseless(theta, x0)
    curve.append(c)
    for u in range(settings.updates):
        if should_stop is not None and should_stop():
            raise LearningStopped(f"cancelled after {counted(u, 'update')}")
        rho = settings.rho(u)
        sigma2 = S.NOISE_SHARES * rho
        eps = rng.standard_normal((K,) + theta.shape) * np.sqrt(sigma2)[None, :, None]
        ctrls = make_ctrls(template, theta[None] + eps)
        walks = walk_all(settings, ctrls, x0, p, N, n_impacts, settings.impact_dt, np.inf)
        Q, phi = rollout_costs(walks, weights, N)
        theta = theta + parameter_step(settings, theta, walks, ctrls, eps, Q, phi, sigma2)
        c, w0 = noiseless(theta, x0)
        if c < best:
            best, best_update = c, u + 1
            x0, best = better_start(w0, x0, best, lambda x: noiseless(theta, x)[0])
        thetas.append(theta.copy())
        curve.append(c)
        costs.append(Q.sum(axis=1) + phi)
        rhos.append(rho)
        if progress is not None:
            progress(u + 1, c, rho)
    # the starting Θ (an earlier job's gait, say) is one of the learning's, from the final x0
    c0 = curve[0] if np.array_equal(x0, settings.initial_state()) else noiseless(thetas[0], x0)[0]
    if c0 < best:
        best, best_update = c0, 0
    result = LearningResult(settings, np.asarray(thetas), np.asarray(curve), np.asarray(costs),
                            np.asarray(rhos), x0, best_update, time.perf_counter() - start, best)
    if settings.learned_gait == "passing":
        result.passing = cheapest_passing(result, should_stop)
    return result


def learning_walk(settings: Settings, theta: np.ndarray, x0: np.ndarray) -> dict:
    """The statistics of the noiseless learning-phase rollout of a gait: ``steps`` samples,
    no saturation, ideal friction."""
    w = walk_all(settings, make_ctrl(settings, theta)[None], x0, plant_params(settings),
                 settings.steps, max_impacts(settings), settings.impact_dt, np.inf)
    return {**gait_statistics(settings, w), "samples_walked": int(w.done[0, 0])}


def test_walk(settings: Settings, theta: np.ndarray, x0: np.ndarray) -> tuple[dict, Walks]:
    """The test phase: ±150 N·m saturation, the scenario's friction, ``test_steps`` strikes."""
    p = plant_params(settings)
    n = max(1, settings.test_steps)
    samples = int(np.ceil(n * TEST_SECONDS_PER_STEP / settings.dt))
    w = walk_all(settings, make_ctrl(settings, theta, TEST_LIMIT)[None], x0, p, samples, n,
                 settings.test_impact_dt, settings.env.test_friction)
    return gait_statistics(settings, w), w


def test_learned(result: LearningResult) -> Walks | None:
    """The test walk of a learning's gait (``LearningResult.gait``) from its final x0, its
    statistics put in ``result.test``; None when the settings ask for no test steps."""
    if result.settings.test_steps <= 0:
        return None
    result.test, walks = test_walk(result.settings, result.gait, result.x0)
    return walks


def learn_and_test(settings: Settings, progress: Callable | None = None,
                   should_stop: Callable[[], bool] | None = None):
    """``learn``, then ``test_learned``; (result, test walks or None)."""
    result = learn(settings, progress=progress, should_stop=should_stop)
    return result, test_learned(result)


def gait_statistics(settings: Settings, w: Walks) -> dict:
    """Table 3/4's figures of a walk (the zero-dynamics ones at its last strike)."""
    done, n_imp, outcome = (int(v) for v in w.done[0])
    rows = W.recorded(done, outcome)
    imp, smp = w.impacts[0, :n_imp], w.samples[0, :rows]
    v_des = settings.weights().v_des
    speed = last_step_speed(w.impacts[0], n_imp)
    last = imp[-1] if n_imp else np.full(W.IMPACT_SIZE, np.nan)
    # the instants just after the strikes are the walk's too (and its largest demands)
    mu = np.concatenate([friction_ratio(smp[:, W.S_FT], smp[:, W.S_FN]),
                         friction_ratio(imp[:, W.I_FT], imp[:, W.I_FN]),
                         friction_ratio(imp[:, W.I_POST_FT], imp[:, W.I_POST_FN])])
    torques = np.concatenate([smp[:, :4], imp[:, W.I_POST_U:W.I_POST_U + 4]])
    t_end = imp[-1, W.I_TIME] if n_imp else 0.0
    distance = float(imp[:, W.I_LENGTH].sum()) if n_imp else 0.0
    return {"steps_walked": n_imp, "outcome": W.OUTCOMES[outcome],
            "speed_last_step": speed, "speed_error": abs(speed - v_des),
            "delta_zero_sq": float(last[W.I_DELTA2]), "cr": float(last[W.I_CR]),
            "v_zero_minus": float(last[W.I_V_MINUS]), "v_zero_max": float(last[W.I_V_MAX]),
            "peak_torque": float(np.abs(torques).max()) if torques.size else float("nan"),
            "mu_req": float(mu.max()) if mu.size else float("nan"),
            "avg_speed": distance / t_end if t_end > 0 else 0.0,
            "nec4": bool(last[W.I_CR] < 0), "nec5": bool(0 < last[W.I_DELTA2] < 1)}
