"""Anjidani et al. 2017, Tables 3 and 4 and Fig. 7: PI²-WG gaits for RABBIT, one per scenario.

Every gait named in ``scenarios`` (G1…G10 of Table 3: a Table 2 scenario, with or without a
Table A.2 controller-model error) is learned from eq. (A.1), from ``restarts`` seeds (``seed``,
``seed`` + 1, …); the learning whose gait's noiseless rollout costs least, PI²-WG's own
objective, is then walked in the test phase (±150 N·m, the scenario's friction, 100 strikes;
the gait is the last Θ, or with ``learned_gait`` "best" the cheapest one, or with "passing"
the cheapest that passes that test, and restarts whose gait passed rank first). With
``error_gaits_from`` "twin" a gait with a model error starts from its error-free twin's tested
gait and x0 instead of eq. (A.1) (Remark 7.4: learning goes on on the changed robot);
``learning_walk`` holds the same figures for its noiseless learning-phase rollout. One gait can
also be learned from several seeds, whose noiseless learning curves are averaged as in Fig. 7.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from core.experiments.base import Experiment, ExperimentResult, require_integers
from core.models.base import Param
from core.pi2 import scenarios as S
from core.pi2.learning import (LEARNED_GAITS, UPDATE_RULES, Settings, learn, learning_walk,
                               test_learned)
from core.pi2.spec import LIMITS, passing_summary, record_bytes, result_artifacts, result_bytes

MAX_SEEDS = 100      # restarts per gait, and seeds of the mean learning curve
STATISTICS = ("speed_error", "delta_zero_sq", "cr", "v_zero_minus", "v_zero_max", "peak_torque",
              "mu_req", "avg_speed", "steps_walked", "speed_last_step", "outcome", "nec4", "nec5")


def _settings(values: dict, gait: str, seed: int, start: dict) -> Settings:
    scenario, error = S.GAITS[gait]
    return Settings(scenario=scenario, model_error=error, updates=int(values["updates"]),
                    rollouts=int(values["rollouts"]), seed=seed,
                    test_steps=int(values["test_steps"]), update_rule=values["update_rule"],
                    learned_gait=values["learned_gait"], **start)


def memory(values: dict) -> int:
    """The records of one update's walks and of a test walk, for the gait with the most
    Bezier coefficients (the learnings run one at a time), and what every learning keeps
    (each restart's, and those of the mean learning curve's seeds)."""
    runs, _ = _learnings(values)
    kept = Counter(gait for gait, _, _ in runs)
    return (max(record_bytes(_settings(values, g, 0, {})) for g in kept)
            + sum(n * result_bytes(_settings(values, g, 0, {})) for g, n in kept.items()))


def _rank(result) -> tuple:
    """Restarts rank by their gait's noiseless cost; with learned_gait "passing", those whose
    gait passed the test come first."""
    failed = result.passing is not None and result.passing.update is None
    return failed, result.gait_cost


def error_free_twin(gait: str) -> str | None:
    """The gait of the same scenario without a model error (G8 → G7), for a gait with one."""
    scenario, error = S.GAITS[gait]
    return S.gait_of(scenario, None) if error is not None else None


def _twin(values: dict, gait: str) -> str | None:
    """The gait a listed gait's learnings start from, if not eq. (A.1)."""
    return error_free_twin(gait) if values["error_gaits_from"] == "twin" else None


def _order(values: dict) -> list[str]:
    """The gaits in learning order: those that start from another gait's after it."""
    return sorted(values["scenarios"], key=lambda g: _twin(values, g) is not None)


def _seeds(values: dict) -> range:
    """The seeds each listed gait is learned from."""
    seed = int(values["seed"])
    return range(seed, seed + int(values["restarts"]))


def _learnings(values: dict) -> tuple[list, list]:
    """Every learning the recipe runs, in order, and those of the mean learning curve. A
    learning is (gait, seed, the gait whose chosen learning it starts from, or None); a
    curve's seed that a listed gait's restart already learned is learned once."""
    runs = [(g, s, _twin(values, g)) for g in _order(values) for s in _seeds(values)]
    n_seeds = int(values["average_seeds"]) if values["average_gait"] != "none" else 0
    averaged = [(values["average_gait"], int(values["seed"]) + i, None) for i in range(n_seeds)]
    return runs + [r for r in averaged if r not in runs], averaged


def run(values: dict, progress=None, should_stop=None) -> ExperimentResult:
    gaits, seeds = list(values["scenarios"]), _seeds(values)
    restarts, averaged = len(seeds), values["average_gait"]
    runs, averaged_runs = _learnings(values)
    n_seeds = len(averaged_runs)
    learned = {}

    def chosen(gait):
        """The tested learning of a listed gait: its best-ranked restart."""
        return min((learned[gait, r, _twin(values, gait)] for r in seeds), key=_rank)

    for i, (gait, s, twin) in enumerate(runs):
        def report(update, cost, rho, i=i, gait=gait):
            if progress is not None:
                progress({"run": i + 1, "runs": len(runs), "gait": gait, "update": update,
                          "cost": cost})

        start = {}
        if twin is not None:
            base = chosen(twin)
            start = {"theta": base.gait, "x0": base.x0}
        learned[gait, s, twin] = learn(_settings(values, gait, s, start), report, should_stop)
    summary = {"gaits": {}, "updates": int(values["updates"]), "restarts": restarts,
               "update_rule": values["update_rule"], "learned_gait": values["learned_gait"],
               "error_gaits_from": values["error_gaits_from"]}
    artifacts = {}
    for gait in gaits:
        twin = _twin(values, gait)
        costs = {r: learned[gait, r, twin].gait_cost for r in seeds}
        result = chosen(gait)
        settings, walks = result.settings, test_learned(result)
        summary["gaits"][gait] = {"scenario": settings.scenario, "model_error": settings.model_error,
                                  **{k: result.test[k] for k in STATISTICS},
                                  "seed": settings.seed, "continued_from": twin,
                                  "restart_costs": {str(k): v for k, v in costs.items()},
                                  "cost_gait": result.gait_cost, "cost_final": float(result.curve[-1]),
                                  "wall_s": result.wall_s,
                                  "gait_update": result.gait_update, **passing_summary(result),
                                  "learning_walk": learning_walk(settings, result.gait, result.x0)}
        artifacts.update(result_artifacts(result, walks, prefix=f"{gait}_"))
    if n_seeds > 0:
        stack = np.asarray([learned[r].curve for r in averaged_runs])
        axes = [{"name": "seed", "unit": "", "divisions": len(stack)},
                {"name": "update", "unit": "", "divisions": stack.shape[1]}]
        artifacts[f"{averaged}_learning_curves"] = (stack, axes, {})
        artifacts[f"{averaged}_learning_curve_mean"] = (stack.mean(axis=0), axes[1:], {})
        summary["learning_curve_mean"] = {"gait": averaged, "seeds": len(stack),
                                          "initial": float(stack[:, 0].mean()),
                                          "final": float(stack[:, -1].mean())}
    return ExperimentResult(summary, artifacts)


def check(values: dict) -> None:
    # PI² weighs rollouts against each other: two at least
    for key, least in (("updates", 1), ("rollouts", 2), ("test_steps", 1), ("seed", 0)):
        require_integers(values, (key,), least, LIMITS[key][1])     # a pi2 job's bounds
    require_integers(values, ("restarts",), 1, MAX_SEEDS)
    require_integers(values, ("average_seeds",), 0, MAX_SEEDS)
    repeated = sorted({g for g in values["scenarios"] if values["scenarios"].count(g) > 1})
    if repeated:
        raise ValueError(f"'scenarios' names {repeated} more than once")
    for gait in values["scenarios"]:
        twin = _twin(values, gait)
        if twin is not None and twin not in values["scenarios"]:
            raise ValueError(f"'error_gaits_from' \"twin\" learns {gait} from {twin}'s gait: "
                             f"add {twin} to 'scenarios'")


EXPERIMENT = Experiment(
    name="anjidani2017",
    description="Anjidani et al. 2017 Tables 3-4 and Fig. 7: PI²-WG learns RABBIT gaits G1-G10 "
                "(flat, external forces, ±18° slopes, with and without controller-model errors) "
                "from the unstable eq. (A.1) gait; each is then walked 100 steps with ±150 N·m "
                "saturation and real friction.",
    params=(
        Param("scenarios", list(S.GAITS), "gaits of Table 3 to learn", choices=tuple(S.GAITS),
              many=True),
        Param("seed", 0, "seed of the exploration noise"),
        Param("restarts", 6, "seeds each gait is learned from (seed, seed + 1, …); the one whose "
              "gait's noiseless rollout costs least is tested"),
        Param("updates", 1500, "PI²-WG updates per gait (the paper: 1500)"),
        Param("update_rule", "table1", "table1: PI²-WG as Table 1; simplified: the simplified "
              "PI² Remark 7.3 compares it with", choices=UPDATE_RULES),
        Param("learned_gait", "final", "final: each learning's last Θ is its gait; best: the "
              "Θ of its cheapest noiseless rollout, whose walk gave x0 (Remark 5.4); passing: "
              "the cheapest Θ that passes the test phase (else the cheapest), chosen by the "
              "test itself",
              choices=LEARNED_GAITS),
        Param("error_gaits_from", "eq_A1", "eq_A1: every gait is learned from eq. (A.1), as in "
              "the paper; twin: a gait with a model error (G2, G4, G6, G8, G10) goes on from "
              "the tested gait and x0 of its error-free twin (G1, G3, G5, G7, G9), learning on "
              "the changed robot as Remark 7.4 proposes", choices=("eq_A1", "twin")),
        Param("rollouts", 10, "noisy rollouts per update, K (the paper: 10)"),
        Param("test_steps", 100, "strikes walked in the test phase"),
        Param("average_gait", "G3", "gait learned from several seeds for the mean learning "
              "curve (Fig. 7)", choices=tuple(S.GAITS) + ("none",)),
        Param("average_seeds", 10, "seeds of the mean learning curve (0: none)"),
    ),
    run=run,
    check=check,
    memory=memory,
)
