"""Request and response shapes of the public API (v1). ``JobSpec`` is the one discriminated
union of job kinds; the spec stored with a job is its JSON dump."""

from __future__ import annotations

import math
from datetime import datetime
from typing import Annotated, Any, Literal, Union

from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, StrictBool, StrictFloat,
                      field_validator, model_validator)

from core.models.base import as_sent
from storage.models import JOB_STATUSES


MAX_DEPTH = 32       # nesting of free-form params (a matrix is 2; storing a deep one fails)


def reject_non_finite(value: Any, where: str = "", depth: int = 0) -> Any:
    """Walk free-form JSON (model or recipe params) and refuse NaN / ±inf anywhere, and
    nesting deeper than MAX_DEPTH."""
    if depth > MAX_DEPTH:
        raise ValueError(f"{where or 'value'} is nested more than {MAX_DEPTH} deep")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where or 'value'} must be finite, got {value}")
    if isinstance(value, dict):
        for k, v in value.items():
            reject_non_finite(v, f"{where}.{k}" if where else str(k), depth + 1)
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            reject_non_finite(v, f"{where}[{i}]", depth + 1)
    return value


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


# a model, recipe, scenario or parameter name: short, so that no error message quoting it is long
Name = Annotated[str, Field(min_length=1, max_length=100)]
Params = dict[Name, Any]


class ModelRef(Strict):
    name: Name = Field(description="a model from GET /v1/models")
    params: Params = Field(default_factory=dict, description="overrides of the model's defaults")

    @field_validator("params")
    @classmethod
    def _finite(cls, v):
        return reject_non_finite(v, "params")


def _number_not_text(value: Any) -> Any:
    if isinstance(value, (str, bytes, bool)):
        raise ValueError(f"must be a JSON number, not {as_sent(value, 40)}")
    return value


# a count or seed: a JSON integer, or a whole number written as a float (31.0); no text
Whole = Annotated[int, BeforeValidator(_number_not_text)]

# Grid and action bounds: beyond this the float32 tables cannot resolve the spacing.
MAX_COORDINATE = 1e9
Coordinate = Annotated[StrictFloat, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
MAX_ACTION_CANDIDATES = 10_000_000   # points of an exhaustive action grid, or samples per state


class Box(Strict):
    lower: list[Coordinate] = Field(min_length=1)
    upper: list[Coordinate] = Field(min_length=1)

    @model_validator(mode="after")
    def _ordered(self):
        if len(self.lower) != len(self.upper):
            raise ValueError(f"lower has {len(self.lower)} entries but upper has {len(self.upper)}")
        return self


class GridSpec(Box):
    divisions: list[Annotated[Whole, Field(le=2**40)]] = Field(min_length=1)   # the budget decides
    periodic: list[StrictBool] | None = Field(default=None, description="default: the model's angle axes, when the grid spans one full turn")

    @model_validator(mode="after")
    def _check(self):
        d = len(self.lower)
        if len(self.divisions) != d or (self.periodic is not None and len(self.periodic) != d):
            raise ValueError("grid lower, upper, divisions (and periodic) must have the same length")
        for i, (lo, hi, n) in enumerate(zip(self.lower, self.upper, self.divisions)):
            if lo >= hi:
                raise ValueError(f"grid axis {i}: lower ({lo}) must be below upper ({hi})")
            if n < 2:
                raise ValueError(f"grid axis {i}: divisions must be >= 2, got {n}")
        return self


class ActionSpec(Box):
    divisions: list[Whole] | None = Field(default=None, description="exhaustive action grid")
    samples: Whole = Field(default=0, ge=0, le=MAX_ACTION_CANDIDATES,
                               description="K random actions per state and sweep (0: grid)")
    seed: Whole = Field(default=0, ge=0, le=2**63 - 1)

    @model_validator(mode="after")
    def _check(self):
        for i, (lo, hi) in enumerate(zip(self.lower, self.upper)):
            if lo > hi:
                raise ValueError(f"action axis {i}: lower ({lo}) is above upper ({hi})")
        if self.samples == 0:
            if self.divisions is None:
                raise ValueError("actions need 'divisions' (or 'samples' > 0 for random sampling)")
            if len(self.divisions) != len(self.lower):
                raise ValueError("actions: divisions must have one entry per action axis")
            if any(n < 1 for n in self.divisions):
                raise ValueError("action divisions must be >= 1")
            if math.prod(self.divisions) > MAX_ACTION_CANDIDATES:
                raise ValueError(f"actions: at most {MAX_ACTION_CANDIDATES:,} grid points")
        elif self.divisions is not None:
            raise ValueError("actions take 'divisions' (exhaustive grid) or 'samples' (random), "
                             "not both")
        return self


class MinTimeCostSpec(Strict):
    type: Literal["min_time"]
    target: Box


class DiscountedCostSpec(Strict):
    type: Literal["discounted"]
    gamma: StrictFloat = Field(gt=0, lt=1, description="discount per step of dt")
    outside_value: StrictFloat | None = Field(default=None, ge=-1e9, le=1e9,
                                              description="value of leaving the grid (the tables "
                                              "are float32); null clamps arrivals onto the grid")


CostSpec = Annotated[Union[MinTimeCostSpec, DiscountedCostSpec], Field(discriminator="type")]


class DPJobSpec(Strict):
    """Grid dynamic programming: semi-Lagrangian value iteration on a state grid."""

    kind: Literal["dp"]
    model: ModelRef
    grid: GridSpec
    actions: ActionSpec
    cost: CostSpec
    dt: StrictFloat = Field(ge=1e-9, le=1e3, description="time step [s]")
    substeps: Whole = Field(default=1, ge=1, le=10_000)
    tolerance: StrictFloat = Field(default=1e-6, gt=0)
    max_iterations: Whole = Field(default=10_000, ge=1, le=10**9)
    basin_epsilon: StrictFloat = Field(default=1e-4, gt=0, lt=1)
    cache_transitions: StrictBool | None = Field(default=None, description="cache f̂(x, u) for the action "
                                           "grid (Stilman's cached model); null: by memory")


class ExperimentJobSpec(Strict):
    """A named recipe from GET /v1/experiments that runs one or more solves."""

    kind: Literal["experiment"]
    name: Name
    params: Params = Field(default_factory=dict)

    @field_validator("params")
    @classmethod
    def _finite(cls, v):
        return reject_non_finite(v, "params")


Matrix = Union[list[StrictFloat], list[list[StrictFloat]]]


class DDPJobSpec(Strict):
    """DDP or minimax DDP (Morimoto et al. 2003) of a trajectory of a DDP model."""

    kind: Literal["ddp"]
    model: Name = Field(description="swing_leg or five_link")
    params: Params = Field(default_factory=dict, description="the model's parameters")
    method: Literal["ddp", "minimax"] = "ddp"
    second_order: StrictBool = Field(default=True, description="keep the dynamics' second "
                               "derivatives (eq. 15); false: Gauss–Newton / iLQR")
    dt: StrictFloat = Field(gt=0, le=1.0)           # core.ddp.spec MAX_DT
    steps: Whole = Field(ge=1, le=20_000)           # core.ddp.spec MAX_STEPS
    x0: list[StrictFloat]
    x_goal: list[StrictFloat] | None = None
    x_ref: list[list[StrictFloat]] | None = None
    u_init: list[list[StrictFloat]] | None = None
    P: Matrix
    R: Matrix
    P_N: Matrix
    G: Matrix | None = None
    raise_G: StrictBool = Field(default=False, description="minimax only: raise G at the steps where "
                          "the game has no saddle for it, instead of failing there")
    max_iterations: Whole = Field(default=100, ge=1, le=10_000)
    tolerance: StrictFloat = Field(default=1e-7, gt=0, lt=1)   # a relative change of the cost

    @field_validator("params")
    @classmethod
    def _finite(cls, v):
        return reject_non_finite(v, "params")


class PI2JobSpec(Strict):
    """PI²-WG learning of a RABBIT gait (Anjidani et al. 2017): updates of the HZD gait's
    Bezier coefficients Θ from noisy rollouts, then a test walk with the learned gait."""

    kind: Literal["pi2"]
    scenario: Name = Field(default="flat", description="flat, force_-30_-100, force_40_-100, "
                          "slope_-18 or slope_18 (Table 2)")
    model_error: Name | None = Field(default=None, description="ME1, ME2 or ME3 (Table A.2): "
                                    "the controller's model errors; null: exact model")
    updates: Whole = Field(default=1500, ge=1, le=100_000, description="PI² updates")
    rollouts: Whole = Field(default=10, ge=2, le=1000, description="noisy rollouts K per update")
    steps: Whole = Field(default=300, ge=1, le=100_000, description="samples per rollout")
    dt: StrictFloat = Field(default=0.01, gt=0, le=1, description="sample time [s]")
    impact_dt: StrictFloat = Field(default=0.001, gt=0, description="fine step at strikes [s]")
    test_impact_dt: StrictFloat = Field(default=1e-4, gt=0, description="fine step at strikes in the test walk [s]")
    rho_init: StrictFloat | None = Field(default=None, gt=0, description="initial noise level; null: the scenario's")
    rho_final: StrictFloat = Field(default=1e-4, gt=0)
    decay_updates: Whole = Field(default=1000, ge=0, le=100_000, description="updates over which ρ falls to rho_final")
    v_des: StrictFloat | None = Field(default=None, gt=0, description="desired speed [m/s]; null: the scenario's")
    degree: Whole | None = Field(default=None, ge=1, le=20, description="Bezier degree L; null: the scenario's")
    theta: list[list[StrictFloat]] | None = Field(default=None, description="initial Θ: 4 rows (q1..q4) "
                                            "of L+1 coefficients; null: eq. (A.1)")
    x0: list[StrictFloat] | None = Field(default=None, description="initial state (q1..q5, q̇1..q̇5); null: Appendix A's")
    seed: Whole = Field(default=0, ge=0, le=2**63 - 1)
    test_steps: Whole = Field(default=100, ge=0, le=10_000, description="strikes of the test walk; 0: none")
    control_cost: StrictFloat = Field(default=0.0, ge=0, description="λ of the control cost (eq. 5.3)")
    update_rule: Name = Field(default="table1", description="table1: PI²-WG as Table 1; "
                             "simplified: Remark 7.3's PI² (one weight per rollout, no projection)")
    learned_gait: Name = Field(default="final", description="final: the last Θ is the gait tested; "
                              "best: the Θ of the cheapest noiseless rollout (whose walk gave x0); "
                              "passing: the cheapest Θ whose test walk passes (all test_steps "
                              "strikes, NEC4, NEC5), else the cheapest")
    continue_from: str | None = Field(default=None, min_length=1, max_length=64,
                                      description="a succeeded pi2 job whose gait (the Θ it "
                                      "tested) and final x0 this job starts from")

    @field_validator("theta")
    @classmethod
    def _rectangular(cls, v):
        if v is not None and len({len(row) for row in v}) > 1:
            raise ValueError(f"theta's rows must have the same length (got {[len(r) for r in v]})")
        return v


JobSpec = Annotated[Union[DPJobSpec, ExperimentJobSpec, DDPJobSpec, PI2JobSpec],
                    Field(discriminator="kind")]

JobStatus = Literal[JOB_STATUSES]
JobKind = Literal["dp", "experiment", "ddp", "pi2"]


class Accepted(BaseModel):
    id: str
    status: JobStatus


class Progress(BaseModel):
    model_config = ConfigDict(extra="allow")
    iteration: int | None = None
    residual: float | None = None
    elapsed_s: float | None = None
    eta_s: float | None = None


class ArtifactInfo(BaseModel):
    name: str
    shape: list[int]
    dtype: str
    nbytes: int
    axes: list[dict[str, Any]]
    attrs: dict[str, Any]
    url: str
    slice_url: str | None = None       # arrays with two or more grid axes only


class JobSummary(BaseModel):
    """A job without its result and artifacts: what a list needs (``GET /v1/jobs?view=summary``)."""

    id: str
    kind: str
    status: JobStatus
    spec: dict[str, Any]
    spec_hash: str
    progress: Progress | None
    error: str | None
    cancel_requested: bool
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    heartbeat_at: datetime | None
    worker: str | None
    code_version: str | None
    attempts: int
    retries: int


class JobOut(JobSummary):
    result: dict[str, Any] | None
    artifacts: list[ArtifactInfo]


NEXT_PAGE = Field(None, description="cursor of the next page (GET /v1/jobs?cursor=...), "
                                     "null when this page is not full")


class JobList(BaseModel):
    jobs: list[JobOut]
    next: str | None = NEXT_PAGE


class JobSummaryList(BaseModel):
    jobs: list[JobSummary]
    next: str | None = NEXT_PAGE


class Deleted(BaseModel):
    id: str
    bytes_freed: int = Field(description="size of the job's artifact folder that was removed")


class WorkerOut(BaseModel):
    name: str
    host: str
    pid: int
    queue: str
    state: Literal["starting", "ready"] = Field(
        description="starting: compiling or loading its kernels; ready: takes jobs")
    started_at: datetime
    beat_at: datetime = Field(description="its last beat; a worker gone quiet for the stale "
                              "limit (STRIDER_HEARTBEAT_STALE_S) is not listed")
    job_id: str | None = Field(description="the job it runs, if any")


class WorkerList(BaseModel):
    workers: list[WorkerOut]


class SliceOut(BaseModel):
    name: str
    axes: list[dict[str, Any]] = Field(description="the two free axes; values[a][b] is at "
                                       "(axes[0] point a, axes[1] point b)")
    coords: dict[str, list[float]] = Field(description="x: coordinates along axes[0], y: along axes[1]")
    at: dict[str, float] = Field(description="coordinate actually used for every other axis, by name")
    at_index: dict[str, int]
    component: int | None
    values: list[list[float | None]] = Field(description="non-finite entries are null")
    min: float | None
    max: float | None
