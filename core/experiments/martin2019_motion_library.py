"""Martin 2019, Ch. 6: a motion library of a solved biped policy.

Rolls out the policy of a finished ``martin2019_basins`` or ``martin2019_biped_policy`` job
(``job``, ``gait``) from a grid of gait-event states, flight apex (FA) and single-support
apex (SSA), in chunks that workers run in parallel. The trajectories are stored as ragged
arrays (``library_rows`` from ``library_offsets[i]`` to ``library_offsets[i + 1]``) beside
their start states; ``GET /v1/jobs/{id}/library/nearest?state=z,x_dot,z_dot`` returns the
trajectory whose start is nearest.
"""

from __future__ import annotations

import numpy as np

from core.biped import library
from core.biped.rollout import PolicyTables
from core.experiments import biped_common as bp
from core.experiments.base import Experiment, ExperimentResult, require_integers
from core.models.base import Param

PHASE_NAMES = bp.PHASES
MAX_TRAJECTORIES = 10**7          # start states of one library (each a stored rollout)


def _names(v: dict) -> list[str]:
    g = v["gait"]
    return [f"{g}_value_{p}" for p in PHASE_NAMES] + [f"{g}_stiffness_{p}" for p in PHASE_NAMES[1:]]


def inputs(v: dict) -> tuple[str, list[str]]:
    return v["job"], _names(v)


def starts(v: dict) -> np.ndarray:
    axis = {k: np.linspace(v[f"{k}_low"], v[f"{k}_high"], int(v[f"{k}_divisions"]))
            for k in ("apex_z", "stance_z", "x_dot")}
    return library.start_states(axis["apex_z"], axis["stance_z"], axis["x_dot"])


def chunks(v: dict) -> int:
    return -(-len(starts(v)) // int(v["chunk_size"]))


def prepare(v: dict, inputs: dict) -> PolicyTables:
    """The solved problem rebuilt from the source job's spec, with its stored tables."""
    source = inputs["__spec__"]["params"]
    targets = bp.targets_of(source)
    target = targets[0] if v["gait"] in ("walking", "policy") else targets[-1]
    problem = bp.problem(source, target)
    g = v["gait"]
    value = [inputs[f"{g}_value_{p}"][0] for p in PHASE_NAMES]
    policy = [np.full(problem.grids[0].shape + (2,), np.nan)] + [
        inputs[f"{g}_stiffness_{p}"][0] for p in PHASE_NAMES[1:]]
    return PolicyTables(problem, value, policy)


def run_chunk(v: dict, tables: PolicyTables, index: int) -> dict[str, np.ndarray]:
    size = int(v["chunk_size"])
    part = starts(v)[index * size:(index + 1) * size]
    return library.roll_out(tables, part, v["duration"], v["min_phase_time"])


def merge(v: dict, parts: list[dict]) -> ExperimentResult:
    lib = library.merge(parts)
    s = starts(v)
    lengths = np.diff(lib["offsets"])
    reached = np.isfinite(lib["reached_at"])
    summary = {"trajectories": len(s), "rows": int(len(lib["rows"])), "chunks": len(parts),
               "reached_fraction": float(reached.mean()), "fell_fraction": float(lib["fell"].mean()),
               "median_reach_s": float(np.median(lib["reached_at"][reached])) if reached.any() else None,
               "mean_rows": float(lengths.mean()),
               "bytes": int(sum(a.nbytes for a in lib.values()) + s.nbytes)}
    n_axis = {"name": "trajectory", "unit": "", "divisions": len(s)}
    artifacts = {
        "library_rows": (lib["rows"], [{"name": "row", "unit": "", "divisions": len(lib["rows"])},
                                       {"name": "column", "unit": "", "divisions": 6,
                                        "labels": list(library.ROW_COLUMNS)}],
                         {"quantity": "ragged trajectories", "offsets": "library_offsets"}),
        "library_offsets": (lib["offsets"], [{"name": "trajectory+1", "unit": "",
                                              "divisions": len(lib["offsets"])}], {}),
        "library_starts": (s, [n_axis, {"name": "column", "unit": "", "divisions": 4,
                                        "labels": list(library.START_COLUMNS)}], {}),
        "library_reached_at": (lib["reached_at"], [n_axis], {"unit": "s"}),
        "library_fell": (lib["fell"], [n_axis], {}),
    }
    return ExperimentResult(summary, artifacts)


def run(v: dict, progress=None, should_stop=None, inputs=None) -> ExperimentResult:
    """All chunks in this process (the worker runs them in parallel instead)."""
    tables = prepare(v, inputs)
    return merge(v, [run_chunk(v, tables, i) for i in range(chunks(v))])


def check(v: dict) -> None:
    require_integers(v, ("apex_z_divisions", "stance_z_divisions", "x_dot_divisions"), 1,
                     bp.MAX_DIVISIONS)
    require_integers(v, ("chunk_size",), 1, 10**9)
    count = (v["apex_z_divisions"] + v["stance_z_divisions"]) * v["x_dot_divisions"]
    if count > MAX_TRAJECTORIES:
        raise ValueError(f"{int(count):,} trajectories ((apex + stance heights) × speeds): at "
                         f"most {MAX_TRAJECTORIES:,}")
    for k in ("apex_z", "stance_z", "x_dot"):
        if v[f"{k}_low"] > v[f"{k}_high"]:
            raise ValueError(f"'{k}_low' must not be above '{k}_high'")
        if v[f"{k}_low"] == v[f"{k}_high"] and v[f"{k}_divisions"] > 1:
            raise ValueError(f"'{k}_low' equals '{k}_high': give {k}_divisions 1, or a range "
                             "(the starts would repeat)")
    if not 0 < v["duration"] <= 10:
        raise ValueError("'duration' must be in (0, 10] s")
    if not 0 <= v["min_phase_time"] <= v["duration"]:
        raise ValueError("'min_phase_time' must lie in [0, duration]")
    if not v["stance_z_low"] > 0 or not v["apex_z_low"] > 0:
        raise ValueError("apex heights must be above the ground")
    if len(starts(v)) > 200_000:
        raise ValueError("at most 200,000 trajectories per library")


EXPERIMENT = Experiment(
    name="martin2019_motion_library",
    description="Martin 2019 Ch. 6: a motion library of a finished biped DP job: rollouts "
                "from a grid of flight-apex and single-support-apex states, run in parallel "
                "chunks, stored as ragged arrays with a nearest-neighbour query.",
    params=bp.SOURCE_PARAMS + (
        Param("apex_z_low", 0.95, "lowest flight-apex height", "m"),
        Param("apex_z_high", 1.15, "highest flight-apex height", "m"),
        Param("apex_z_divisions", 101, "flight-apex heights"),
        Param("stance_z_low", 0.85, "lowest single-support apex height (leg vertical)", "m"),
        Param("stance_z_high", 1.0, "highest single-support apex height", "m"),
        Param("stance_z_divisions", 101, "single-support apex heights"),
        Param("x_dot_low", 0.0, "slowest start", "m/s"),
        Param("x_dot_high", 4.0, "fastest start", "m/s"),
        Param("x_dot_divisions", 150, "start speeds (default: 30,300 trajectories in all)"),
        Param("duration", 1.0, "length of each trajectory", "s"),
        Param("min_phase_time", 0.05, "least time between phase changes (Sec. 3.4.4)", "s"),
        Param("chunk_size", 2000, "trajectories per parallel chunk"),
    ),
    run=run,
    check=check,
    inputs=inputs,
    chunks=chunks,
    prepare=prepare,
    run_chunk=run_chunk,
    merge=merge,
)
