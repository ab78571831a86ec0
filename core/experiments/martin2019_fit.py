"""Martin 2019, Ch. 4 (Tables 4.2–4.7): linear models of a solved biped DP, per phase.

Reads the tables of a finished ``martin2019_basins`` or ``martin2019_biped_policy`` job
(``job``, ``gait`` names which solve: walking, running or policy), samples ≤ 50,000 nodes per
phase inside the basin (value below the fail value), fits the stance stiffness or the value, removes outliers by OGK robust covariance, fits every subset of the
Table 4.1 basis functions up to ``max_terms`` by SVD least squares and returns the best
subset, its weights and R² for each size (``core.fitting``). The leg's rest length and the
fail value that marks the basin are the solve's own, read from the job's spec.

State variables per phase: z, ẋ, ż (and l0) everywhere; in single support the stance leg's
length l, rate l̇ and foot position relative to the mass x_foot; in double support those of
the leading leg.
"""

from __future__ import annotations

import math

import numpy as np

from core.experiments import biped_common as bp
from core.experiments.base import Experiment, ExperimentResult, require_integers
from core.fitting.basis import COM_BASIS, LEG_BASIS
from core.fitting.fit import MAX_SAMPLES, fit_value_function
from core.models.base import Param

PHASES = ("flight", "single", "double")
MAX_FITS = 200_000


def _phases(v: dict) -> tuple[str, ...]:
    return PHASES if v["quantity"] == "value" else PHASES[1:]


def _names(v: dict) -> list[str]:
    """The value table of every phase fitted (it marks the basin), and its stiffness table."""
    names = [f"{v['gait']}_value_{phase}" for phase in _phases(v)]
    if v["quantity"] == "stiffness":
        names += [f"{v['gait']}_stiffness_{phase}" for phase in _phases(v)]
    return names


def inputs(v: dict) -> tuple[str, list[str]]:
    """The job and artifacts this recipe reads."""
    return v["job"], _names(v)


def _coordinates(axes: list[dict]) -> list[np.ndarray]:
    grid = [a for a in axes if "lower" in a]
    return np.meshgrid(*[np.linspace(a["lower"], a["upper"], a["divisions"]) for a in grid],
                       indexing="ij")


def state_variables(phase: str, axes: list[dict], l0: float) -> dict[str, np.ndarray]:
    """The variables of the Table 4.1 basis at every node of a phase's grid (C order, flat)."""
    c = [a.ravel() for a in _coordinates(axes)]
    if phase == "flight":
        z, xd, zd = c
        return {"z": z, "xd": xd, "zd": zd, "l0": l0}
    if phase == "single":
        alpha, l, xd, zd = c
        foot = l * np.cos(alpha)
        z = l * np.sin(alpha)
    else:
        lead, trail, d, xd, zd = c
        along = (trail ** 2 - lead ** 2 + d ** 2) / (2 * d)
        z = np.sqrt(np.maximum(trail ** 2 - along ** 2, 0.0))
        l, foot = lead, d - along
    return {"z": z, "xd": xd, "zd": zd, "l0": l0, "l": l, "x_foot": foot,
            "ld": (-foot * xd + z * zd) / l}


def source_model(inputs: dict) -> tuple[float, float]:
    """The rest length l0 and the fail value of the solve the tables come from: the basin is
    where its value lies below its own fail value, and the basis reads its own l0."""
    params = inputs["__spec__"].get("params", {})
    return float(params.get("leg_length", 1.0)), float(params.get("fail_value", 1.0))


def run(v: dict, progress=None, should_stop=None, inputs=None) -> ExperimentResult:
    leg_length, fail_value = source_model(inputs)
    summary = {"job": v["job"], "gait": v["gait"], "quantity": v["quantity"],
               "leg_length": leg_length, "fail_value": fail_value}
    artifacts = {}
    for phase in _phases(v):
        value, axes = inputs[f"{v['gait']}_value_{phase}"]
        inside = np.asarray(value) < fail_value * (1 - 1e-4)
        target = np.asarray(value, dtype=np.float64)
        if v["quantity"] == "stiffness":  # the stance leg in single support, the leading leg in double
            stiffness = np.asarray(inputs[f"{v['gait']}_stiffness_{phase}"][0], dtype=np.float64)
            target = stiffness[..., 0] if phase == "single" else stiffness[..., 1]
        target = np.where(inside, target, np.nan)
        basis = list(COM_BASIS) + ([] if phase == "flight" else list(LEG_BASIS))
        fit = fit_value_function(state_variables(phase, axes, leg_length), target, basis,
                                 int(v["max_terms"]), int(v["samples"]), int(v["seed"]))
        summary[phase] = {"samples": fit.samples, "kept": fit.kept,
                          "table": [{"size": len(row.terms), "r2": row.r2, "terms": list(row.terms),
                                     "weights": row.weights} for row in fit.table]}
        if should_stop is not None and should_stop():
            from core.dp.problem import SolveCancelled
            raise SolveCancelled("cancelled between phases")
    return ExperimentResult(summary, artifacts)


def check(v: dict) -> None:
    require_integers(v, ("max_terms", "samples"), 1)
    require_integers(v, ("seed",), 0)
    if v["samples"] > MAX_SAMPLES:
        raise ValueError(f"'samples' may be at most {MAX_SAMPLES:,} per phase (Ch. 4)")
    if v["samples"] < v["max_terms"] + 2:
        raise ValueError(f"'samples' must be at least max_terms + 2 = {int(v['max_terms']) + 2}: "
                         "a fit of max_terms terms and a constant needs more points than weights")
    candidates = len(COM_BASIS) + len(LEG_BASIS)
    if v["max_terms"] > candidates:
        raise ValueError(f"'max_terms' may be at most {candidates}")
    fits = sum(math.comb(candidates, k) for k in range(1, int(v["max_terms"]) + 1))
    if fits > MAX_FITS:
        raise ValueError(f"max_terms {int(v['max_terms'])} needs {fits:,} least-squares fits per "
                         f"phase; at most {MAX_FITS:,} (max_terms <= 5)")


EXPERIMENT = Experiment(
    name="martin2019_fit",
    description="Martin 2019 Ch. 4 (Tables 4.2-4.7): fit linear models over the Table 4.1 "
                "basis functions to a finished biped DP job's value or stiffness tables, per "
                "phase, with OGK outlier removal and exhaustive subset search.",
    params=bp.SOURCE_PARAMS + (
        Param("quantity", "stiffness", "what to fit: the stance stiffness policy or the value",
              choices=("stiffness", "value")),
        Param("max_terms", 4, "largest model size searched exhaustively"),
        Param("samples", MAX_SAMPLES, "nodes sampled per phase (at most 50,000)"),
        Param("seed", 0, "seed of the sampling"),
    ),
    run=run,
    check=check,
    inputs=inputs,
)
