"""Thesis Tables 4.4–4.7: fits of minimum-force and minimum-power policies, walking and running.

    PYTHONPATH=. .venv/bin/python bench/biped_cost_fits.py [--grid medium] [--out FILE]

Runs the same recipes a job runs (``martin2019_biped_policy``, then ``martin2019_fit`` of its
value tables) for the force (eq. 3.11) and positive-power (eq. 3.12) costs and both targets,
in one process, and prints each phase's R² for sizes 1–4 with the best single term. It takes
the better part of an hour on two cores; the JSON of every fit goes to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time

from bench.biped_sweep import GRIDS
from core.experiments import get_experiment

TARGETS = {"running": (0.95, 3.0, -1.0), "walking": (0.92, 1.2, 0.4)}
# μ_F, μ_power ≈ 1/(m g) and 1/(m g · 1 m/s): body-weight support costs about 1 per second
COSTS = {"force": {"cost": "force", "mu_force": 1.27e-3},
         "power": {"cost": "power", "mu_power": 1.27e-3}}


def policy_params(grid: str, cost: dict, target: tuple, max_rounds: int) -> dict:
    fz, a, l, d = GRIDS[grid]
    z, x_dot, z_dot = target
    return {"flight_z_divisions": fz, "alpha_deg_divisions": a, "leg_divisions": l,
            "step_divisions": d, "target_z": z, "target_x_dot": x_dot, "target_z_dot": z_dot,
            "fail_value": 10.0, "tolerance": 1e-4, "max_rounds": max_rounds,
            "rollout_duration": 1.0, **cost}


def fit_inputs(artifacts: dict) -> dict:
    return {name: (array, axes) for name, (array, axes, _) in artifacts.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="medium", choices=list(GRIDS))
    ap.add_argument("--max-rounds", type=int, default=120)
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    policy, fit = get_experiment("martin2019_biped_policy"), get_experiment("martin2019_fit")
    report = {}
    for cost_name, cost in COSTS.items():
        for gait, target in TARGETS.items():
            v = policy.validate(policy_params(args.grid, cost, target, args.max_rounds))
            started = time.perf_counter()
            solved = policy.run(v)
            f = fit.validate({"job": "local", "gait": "policy", "quantity": "value",
                              "fail_value": 10.0})
            fitted = fit.run(f, inputs=fit_inputs(solved.artifacts)).summary
            s = solved.summary
            key = f"{cost_name}_{gait}"
            report[key] = {"rounds": s["rounds"], "converged": s["converged"],
                           "wall_s": round(time.perf_counter() - started, 1),
                           "states": s["states"], "basin_states": s["basin_states"],
                           "fits": {ph: fitted[ph] for ph in ("flight", "single", "double")}}
            rows = {ph: [round(r["r2"], 2) for r in fitted[ph]["table"]]
                    for ph in ("flight", "single", "double")}
            firsts = {ph: fitted[ph]["table"][0]["terms"] for ph in rows}
            print(f"{key}: {s['rounds']} rounds, {report[key]['wall_s']} s, basin "
                  f"{s['basin_states']:,}/{s['states']:,}; R² {rows}; best single {firsts}",
                  flush=True)
            if args.out:
                with open(args.out, "w") as fh:
                    json.dump(report, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
