"""Semantic checks of a spec that passed the schema, done by the core itself (the API never
solves): the model exists, dimensions match, the tables fit the memory budget."""

from __future__ import annotations

import hashlib
import json

from api.schemas import DPJobSpec, ExperimentJobSpec
from storage.settings import Settings

GIB = 1024 ** 3


class SpecError(ValueError):
    """A spec that is well formed but cannot be run; the message is shown to the user."""


def canonical(spec: DPJobSpec | ExperimentJobSpec) -> dict:
    return spec.model_dump(mode="json", exclude_none=True)


def spec_hash(spec: dict) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def check(spec: DPJobSpec | ExperimentJobSpec, settings: Settings) -> dict:
    """Return the spec to store, or raise ``SpecError``."""
    stored = canonical(spec)
    if isinstance(spec, DPJobSpec):
        check_dp(stored, settings)
    else:
        stored["params"] = check_experiment(spec)
    return stored


def check_dp(stored: dict, settings: Settings) -> None:
    from core.dp.spec import problem_from_spec, table_bytes

    try:
        problem = problem_from_spec(stored)
    except ValueError as exc:
        raise SpecError(str(exc)) from None
    need = table_bytes(problem)
    if need > settings.max_table_bytes:
        dims = problem.grid.shape
        states = (f"{dims[0]}^{len(dims)}" if len(set(dims)) == 1 else "×".join(map(str, dims)))
        raise SpecError(f"grid too large: needs {need / GIB:.1f} GiB of tables ({states} = "
                        f"{problem.grid.size:,} states); budget {settings.max_table_bytes / GIB:.1f} GiB "
                        f"(STRIDER_MAX_TABLE_BYTES)")


def check_experiment(spec: ExperimentJobSpec) -> dict:
    from core.experiments import get_experiment

    try:
        experiment = get_experiment(spec.name)
        return experiment.validate(dict(spec.params))
    except ValueError as exc:
        raise SpecError(str(exc)) from None
