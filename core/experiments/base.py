"""A named, parameterised recipe that runs one or more solves and summarises them."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable

# require_integers lives with the parameter checks; the recipes import it from here
from core.models.base import (MAX_MODEL_PARAM, Param, describe_params, fill_params,  # noqa: F401
                              as_sent, is_number, require_integers, short)


def _bounded(owner: str, param: Param, value):
    """A float parameter within ±MAX_MODEL_PARAM (a physical constant, weight or time step:
    beyond it the recipes' models only overflow), made a float so an integer as large as
    10**30 cannot reach NumPy or Numba as an object; an integer one within 64 bits."""
    if isinstance(param.default, float):
        if not abs(value) <= MAX_MODEL_PARAM:
            raise ValueError(f"{owner}: parameter '{param.name}' must lie within "
                             f"±{MAX_MODEL_PARAM:g} (got {as_sent(value)})")
        return float(value)
    if not abs(value) <= 2**63 - 1:
        raise ValueError(f"{owner}: parameter '{param.name}' must lie within ±(2**63 - 1) "
                         f"(got {as_sent(value)})")
    return value


@dataclass
class Stages:
    """A recipe that runs as a sequence of named stages: before each one a cancel is honoured
    and the stage is reported as progress ``{"stage", "stage_index", "stages"}``."""

    total: int
    progress: Callable | None = None
    should_stop: Callable[[], bool] | None = None
    done: int = 0
    current: str = ""

    def begin(self, name: str) -> None:
        self._stop_if_asked(f"cancelled after {self.done} of {self.total} stages, before {name}")
        self.done += 1
        self.current = name
        if self.progress is not None:
            self.progress({"stage": name, "stage_index": self.done, "stages": self.total})

    def check(self, where: str) -> None:
        """Within the current stage: raise SolveCancelled if a stop was asked for."""
        self._stop_if_asked(f"cancelled in stage {self.done} of {self.total} ({self.current}), "
                            f"{where}")

    @contextmanager
    def naming_cancels(self):
        """Around a recipe's stages: a cancel raised by what a stage runs (a design's
        "cancelled after 6 iterations", a nested recipe's own stages) names this stage too."""
        from core.dp.problem import SolveCancelled
        try:
            yield
        except SolveCancelled as exc:
            if not self.done or getattr(exc, "stages", None) is self:
                raise                              # raised by these stages themselves
            named = SolveCancelled(f"cancelled in stage {self.done} of {self.total} "
                                   f"({self.current}): {str(exc).removeprefix('cancelled ')}")
            named.stages = self
            raise named from exc

    def _stop_if_asked(self, message: str) -> None:
        if self.should_stop is not None and self.should_stop():
            from core.dp.problem import SolveCancelled
            stopped = SolveCancelled(message)
            stopped.stages = self                  # naming_cancels leaves it as it is
            raise stopped


class NoCheckpoints:
    """The ``checkpoints`` of a resumable recipe run outside a worker: start fresh, report
    to ``progress``."""

    def __init__(self, progress=None):
        self._progress = progress

    def resume(self, key: str, size: int):
        return None, 0

    def progress(self, key: str = ""):
        return self._progress


@dataclass
class ExperimentResult:
    """What a recipe returns.

    Attributes:
        summary: JSON-ready figures (the job's result summary).
        artifacts: name -> (array, axes metadata, extra attributes).
    """

    summary: dict
    artifacts: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Experiment:
    """A registered recipe.

    Attributes:
        name: registry key (``name`` in an experiment job spec).
        description: what it reproduces, citing the paper.
        params: settable parameters with defaults.
        run: ``run(values, progress, should_stop) -> ExperimentResult``; ``progress``
            and ``should_stop`` are handed to every solve the recipe makes.
        check: optional ``check(values)`` raising ValueError for bad combinations.
        resumable: ``run`` also takes ``checkpoints``, an object with
            ``resume(key, size) -> (initial tables or None, start iteration)`` and
            ``progress(key) -> callback``, one key per solve, so that a job re-claimed after
            its worker died resumes its solves (the worker supplies it).
        memory: optional ``memory(values)``, the bytes of tables a run holds at its peak,
            checked against the service's table budget before the job is queued.
        inputs: optional ``inputs(values) -> (job id, artifact names)``: arrays of another,
            finished job that ``run`` reads; the worker passes them as
            ``inputs={name: (array, axes)}`` plus ``"__spec__"``, that job's spec (core
            itself opens no files).
        chunks, prepare, run_chunk, merge: a recipe made of independent chunks:
            ``chunks(values)`` how many, ``prepare(values, inputs)`` what every chunk needs,
            built once per process (default: the inputs themselves), ``run_chunk(values,
            prepared, i)`` one chunk's arrays, ``merge(values, parts)`` the result from every
            chunk's arrays in order. Workers run the chunks in parallel; ``run`` must give
            the same result in one process.
    """

    name: str
    description: str
    params: tuple[Param, ...]
    run: Callable[..., ExperimentResult]
    check: Callable[[dict], None] | None = None
    resumable: bool = False
    memory: Callable[[dict], int] | None = None
    inputs: Callable[[dict], tuple[str, list[str]]] | None = None
    chunks: Callable[[dict], int] | None = None
    prepare: Callable[[dict, dict], object] | None = None
    run_chunk: Callable[[dict, object, int], dict] | None = None
    merge: Callable[[dict, list[dict]], "ExperimentResult"] | None = None

    def validate(self, values: dict | None) -> dict:
        """Defaults filled in; unknown, non-numeric, non-finite or far too large values
        rejected; a number whose default is a float made a float."""
        full = fill_params(f"experiment '{self.name}'", self.params, values)
        for p in self.params:
            if p.text or p.choices is not None or not is_number(p.default):
                continue
            full[p.name] = _bounded(f"experiment '{self.name}'", p, full[p.name])
            if p.flag and full[p.name] not in (0, 1):
                raise ValueError(f"experiment '{self.name}': parameter '{p.name}' must be 0 or 1 "
                                 f"(got {as_sent(full[p.name])})")
        if self.check is not None:
            self.check(full)
        return full

    def prepared(self, values: dict, inputs: dict):
        """What ``run_chunk`` takes: ``prepare(values, inputs)``, or the inputs."""
        return self.prepare(values, inputs) if self.prepare is not None else inputs

    def describe(self) -> dict:
        return {"name": self.name, "description": self.description,
                "params": describe_params(self.params)}
