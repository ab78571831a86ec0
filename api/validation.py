"""Semantic checks of a spec that passed the schema, done by the core itself (the API never
solves): the model exists, dimensions match, the tables fit the memory budget."""

from __future__ import annotations

import hashlib
import json
import math

from api.schemas import DDPJobSpec, DPJobSpec, ExperimentJobSpec, PI2JobSpec
from storage.settings import Settings

GIB = 1 << 30


class SpecError(ValueError):
    """A spec that is well formed but cannot be run; the message is shown to the user."""


# what the core's checks raise for a spec they cannot run (OverflowError: a number that
# only overflows, like a speed of 1e300 squared)
BAD_SPEC = (ValueError, TypeError, KeyError, OverflowError)


AnySpec = DPJobSpec | ExperimentJobSpec | DDPJobSpec | PI2JobSpec


def canonical(spec: AnySpec) -> dict:
    return spec.model_dump(mode="json", exclude_none=True)


def spec_hash(spec: dict) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def check(spec: AnySpec, settings: Settings, session=None) -> dict:
    """Return the spec to store, or raise ``SpecError``. ``session`` (SQL) lets a recipe that
    reads another job's arrays be checked against that job."""
    stored = canonical(spec)
    if isinstance(spec, DPJobSpec):
        check_dp(stored, settings)
    elif isinstance(spec, DDPJobSpec):
        check_ddp(stored)
    elif isinstance(spec, PI2JobSpec):
        check_pi2(stored, settings, session)
    else:
        stored["params"] = check_experiment(spec, settings, session)
    return stored


def sources(stored: dict) -> list[str]:
    """The ids of the jobs a checked spec reads: a pi2 job's ``continue_from``, a recipe's
    input job."""
    if stored["kind"] == "pi2":
        return [stored["continue_from"]] if stored.get("continue_from") else []
    if stored["kind"] != "experiment":
        return []
    from core.experiments import get_experiment

    experiment = get_experiment(stored["name"])
    return [] if experiment.inputs is None else [experiment.inputs(stored["params"])[0]]


def check_dp(stored: dict, settings: Settings) -> None:
    from core.dp.solver import VALUE_TABLE_BYTES, require_bounded_sweeps
    from core.dp.spec import problem_from_spec, table_bytes

    divisions = stored["grid"]["divisions"]
    floor = math.prod(divisions) * VALUE_TABLE_BYTES   # before building the grid's axes
    if floor > settings.max_table_bytes:
        raise SpecError(budget_message(floor, divisions, settings))
    try:
        problem = problem_from_spec(stored)
    except ValueError as exc:
        raise SpecError(str(exc)) from None
    need = table_bytes(problem)
    if need > settings.max_table_bytes:
        raise SpecError(budget_message(need, divisions, settings))
    try:
        require_bounded_sweeps(problem)
    except ValueError as exc:
        raise SpecError(str(exc)) from None


def check_ddp(stored: dict) -> None:
    from core.ddp.spec import problem_from_spec

    try:
        problem_from_spec(stored)
    except BAD_SPEC as exc:
        raise SpecError(str(exc)) from None


def check_pi2(stored: dict, settings: Settings, session=None) -> None:
    """The core's checks of the fields (with ``continue_from``'s gait and x0, which must come
    from a succeeded pi2 job), and the memory of one update's rollout records."""
    from core.pi2.learning import TEST_SECONDS_PER_STEP
    from core.pi2.spec import check_start, record_parts, settings_from_spec

    try:
        check_start(stored)            # before reading the job continue_from names
        inputs = None
        source = stored.get("continue_from")
        if source is not None and session is not None:
            inputs = pi2_inputs(session, settings, source)
        learning = settings_from_spec(stored, inputs)
        parts = record_parts(learning)
    except BAD_SPEC as exc:
        raise SpecError(str(exc)) from None
    if sum(parts.values()) > settings.max_table_bytes:
        raise SpecError(f"pi2 job too large: needs {size(sum(parts.values()))}: "
                        f"{size(parts['rollouts'])} for one update's rollout records (rollouts × "
                        f"steps = {learning.rollouts:,} × {learning.steps:,}), "
                        f"{size(parts['test'])} for the test walk's ({learning.test_steps:,} "
                        f"strikes of up to {TEST_SECONDS_PER_STEP:g} s at dt = {learning.dt:g} s) "
                        f"and {size(parts['kept'])} for {learning.updates:,} updates' Θ and "
                        f"costs; budget {size(settings.max_table_bytes)} (STRIDER_MAX_TABLE_BYTES)")


def pi2_inputs(session, settings: Settings, source: str) -> dict:
    """``continue_from``'s gait and x0, as ``core.pi2.spec.settings_from_spec`` takes them."""
    from core.pi2.spec import continuation, continuation_names
    from storage import artifacts, jobs

    job = jobs.get(session, source)
    if job is None:
        raise SpecError(f"continue_from: job {source} does not exist")
    if job.kind != "pi2":
        article = "an" if job.kind[0] in "aeiou" else "a"
        hint = ("; to go on from one of its gaits, give that gait's Θ and x0 artifacts (e.g. "
                "G1_gait, G1_x0) as 'theta' and 'x0'") if job.kind == "experiment" else ""
        raise SpecError(f"continue_from: job {source} is {article} {job.kind} job, not a pi2 "
                        f"job{hint}")
    if job.status != "succeeded":
        raise SpecError(f"continue_from: job {source} is {job.status}; it must have succeeded")
    found = {a.name: a.path for a in job.artifacts}
    names = continuation_names(found)
    missing = [n for n in names if n not in found]
    if missing:
        raise SpecError(f"continue_from: job {source} has no artifact(s) {missing}")
    try:
        return continuation({n: artifacts.read_array(settings.artifact_dir, found[n]) for n in names})
    except artifacts.ArtifactMissing as exc:
        raise SpecError(f"continue_from: {exc}") from None


def budget_message(need: int, divisions: list[int], settings: Settings) -> str:
    shape = (f"{divisions[0]}^{len(divisions)}" if len(set(divisions)) == 1
             else "×".join(map(str, divisions)))
    return (f"grid too large: needs {size(need)} of tables ({shape} = "
            f"{math.prod(divisions):,} states); budget {size(settings.max_table_bytes)} "
            f"(STRIDER_MAX_TABLE_BYTES)")


def size(n: int) -> str:
    for unit, scale in (("GiB", GIB), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale or unit == "KiB":
            value = n / scale
            return f"{value:,.1f} {unit}" if value < 1e6 else f"{value:.3g} {unit}"


def check_experiment(spec: ExperimentJobSpec, settings: Settings, session=None) -> dict:
    from core.experiments import get_experiment

    try:
        experiment = get_experiment(spec.name)
        params = whole_numbers(experiment.params, experiment.validate(dict(spec.params)))
        need = experiment.memory(params) if experiment.memory else 0
    except BAD_SPEC as exc:
        raise SpecError(str(exc)) from None
    if need > settings.max_table_bytes:
        raise SpecError(f"experiment too large: needs {size(need)} of tables; budget "
                        f"{size(settings.max_table_bytes)} (STRIDER_MAX_TABLE_BYTES)")
    if experiment.inputs is not None and session is not None:
        check_inputs(session, settings, *experiment.inputs(params))
    return params


def whole_numbers(declared, params: dict) -> dict:
    """A recipe's count, seed or flag (an integer default) given as a whole float (121.0, as
    the other job kinds accept) stored as the integer, so that its spec and ``spec_hash`` are
    those of the same spec written with 121."""
    for p in declared:
        value = params.get(p.name)
        if (isinstance(p.default, int) and not isinstance(p.default, bool)
                and isinstance(value, float) and value.is_integer()):
            params[p.name] = int(value)
    return params


def check_inputs(session, settings: Settings, source: str, names: list[str]) -> None:
    """The job a recipe reads must exist, have succeeded and hold the arrays it needs, with
    their files (their chunks are listed, not read)."""
    from storage import artifacts, jobs

    job = jobs.get(session, source)
    if job is None:
        raise SpecError(f"job {source} does not exist")
    if job.status != "succeeded":
        raise SpecError(f"job {source} is {job.status}; it must have succeeded")
    missing = sorted(set(names) - {a.name for a in job.artifacts})
    if missing:
        raise SpecError(f"job {source} has no artifact(s) {missing} (is it a biped DP job "
                        f"with that gait?)")
    paths = {a.name: a.path for a in job.artifacts}
    try:
        for name in names:
            z = artifacts.open_array(settings.artifact_dir, paths[name])
            artifacts.require_chunks(z, settings.artifact_dir, paths[name])
    except artifacts.ArtifactMissing as exc:
        raise SpecError(f"job {source} cannot be read: {exc}") from None
