"""What every model is: data (parameters, names, defaults) plus Numba kernels.

A model defines two kernels from its equations,

    dynamics(x: f8[::1], u: f8[::1], p: f8[::1], dx: f8[::1]) -> None   # writes dx/dt
    running_cost(x: f8[::1], u: f8[::1], p: f8[::1]) -> float             # cost per second

and the one the solvers call, ``step``, which is always the same three lines
(``core.integration.integrate`` over its own two kernels):

    step(x, u, p, dt: f8, substeps: i8, work: f8[:, ::1], out: f8[::1]) -> float   # ∫C dt

Solvers take ``step`` as a first-class function of this fixed signature, so one
compiled (and disk-cached) solver serves every model. It is one indirect call
per backup: Numba cannot inline through a function pointer, and an indirect
call per RK4 stage cost three times the arithmetic. ``p`` is the model's packed
parameter vector (see ``Model.resolve``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from numba import types

# A model's physical parameters (masses, lengths, gains, weights): beyond it a model's
# dynamics only overflow, and the solve fails in its first sweep.
MAX_MODEL_PARAM = 1e9
MAX_TEXT = 100       # a free-text parameter (an id): no error message quoting it is long
VECTOR = types.float64[::1]
DYNAMICS_SIGNATURE = types.void(VECTOR, VECTOR, VECTOR, VECTOR)
COST_SIGNATURE = types.float64(VECTOR, VECTOR, VECTOR)
STEP_SIGNATURE = types.float64(VECTOR, VECTOR, VECTOR, types.float64, types.int64,
                                types.float64[:, ::1], VECTOR)
StepType = types.FunctionType(STEP_SIGNATURE)


@dataclass(frozen=True)
class Param:
    """One user-settable model parameter.

    Attributes:
        name: key in the job spec's ``model.params``.
        default: value used when the spec leaves it out (number or nested list).
        description: one line for the dashboard form and ``GET /v1/models``.
        unit: SI unit, or "" when dimensionless.
        choices: for a named option (a string), the values it accepts.
        text: a free string (an id), not a number.
        many: with ``choices``, a non-empty list of them rather than one.
        flag: an on/off switch, 0 or 1 (the dashboard shows a checkbox).
    """

    name: str
    default: Any
    description: str
    unit: str = ""
    choices: tuple[str, ...] | None = None
    text: bool = False
    many: bool = False
    flag: bool = False


def largest_magnitude(value) -> float:
    """The largest |x| in a number or a (nested, possibly ragged) list of numbers."""
    if isinstance(value, (list, tuple)):
        return max((largest_magnitude(v) for v in value), default=0.0)
    try:
        return abs(float(value))
    except OverflowError:          # an integer beyond any float
        return math.inf


def _short_text(value) -> bool:
    """A non-empty string of at most MAX_TEXT characters that UTF-8 can encode (no lone
    surrogates, which SQL drivers cannot store or look up)."""
    if not isinstance(value, str) or not value.strip() or len(value) > MAX_TEXT:
        return False
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def fill_params(owner: str, params: tuple[Param, ...], values: dict | None) -> dict:
    """``values`` with defaults filled in; unknown, non-numeric or non-finite ones rejected."""
    values = dict(values or {})
    known = {p.name for p in params}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"{owner} has no parameter(s) {short(unknown, 300)}; known: {sorted(known)}")
    full = {p.name: values.get(p.name, p.default) for p in params}
    for p in params:
        key, value = p.name, full[p.name]
        if p.text:
            if not _short_text(value):
                raise ValueError(f"{owner}: parameter '{key}' must be a non-empty string of at "
                                 f"most {MAX_TEXT} characters of Unicode text")
            continue
        if p.choices is not None:
            if p.many and (not isinstance(value, (list, tuple)) or not value):
                raise ValueError(f"{owner}: parameter '{key}' must be a non-empty list of "
                                 f"{list(p.choices)}, got {as_sent(value)}")
            bad = [v for v in (value if p.many else [value]) if v not in p.choices]
            if bad:
                raise ValueError(f"{owner}: parameter '{key}' must be one of {list(p.choices)}, "
                                 f"got {as_sent(bad[0])}")
            continue
        if not numeric_like(value, p.default):
            raise ValueError(f"{owner}: parameter '{key}' must be {numeric_form(p.default)}, "
                             f"got {as_sent(value)}")
        try:
            arr = np.asarray(value, dtype=np.float64)
        except OverflowError:
            raise ValueError(f"{owner}: parameter '{key}' must be finite (got an integer beyond "
                             "any float)") from None
        except (TypeError, ValueError):
            raise ValueError(f"{owner}: parameter '{key}' must be a regular (not ragged) list "
                             f"of numbers, got {as_sent(value)}") from None
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{owner}: parameter '{key}' must be finite")
    return full


def is_number(v) -> bool:
    """A real number (bools are not)."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def require_integers(values: dict, keys, minimum: int, maximum: int | None = None) -> None:
    """Raise ValueError unless every ``values[key]`` is a whole number >= ``minimum`` (and
    <= ``maximum``: counts that size a run's memory or time are bounded)."""
    for key in keys:
        v = values[key]
        whole = is_number(v) and (isinstance(v, int) or (math.isfinite(v) and int(v) == v))
        if not whole or v < minimum or (maximum is not None and v > maximum):
            span = f"in [{minimum}, {maximum}]" if maximum is not None else f">= {minimum}"
            raise ValueError(f"'{key}' must be an integer {span} (got {v!r})")


def _numbers(v) -> bool:
    """A number, or a (nested) list of them."""
    if isinstance(v, (list, tuple)):
        return all(_numbers(e) for e in v)
    return is_number(v)


def numeric_like(value, default) -> bool:
    """A number where the default is one, a (nested) list of numbers where it is a list:
    "0.3" or [0.3] for a scalar parameter is a mistake, not a value."""
    if isinstance(default, (list, tuple, np.ndarray)):
        return isinstance(value, (list, tuple)) and _numbers(value)
    return is_number(value)


def numeric_form(default) -> str:
    return "a list of numbers" if isinstance(default, (list, tuple, np.ndarray)) else "a number"


def check_params(model: str, given: dict, defaults: dict) -> None:
    """ValueError naming the first of ``given`` that ``defaults`` (name → default) does not
    know, that is not a number (or a list of numbers where the default is a list or None), or
    that lies beyond ±MAX_MODEL_PARAM; run before the model's own checks."""
    for key, value in given.items():
        if key not in defaults:
            raise ValueError(f"model {model} has no parameter {key!r}; known: {sorted(defaults)}")
        form = [0.0] if defaults[key] is None else defaults[key]
        if not numeric_like(value, form):
            raise ValueError(f"model parameter '{key}' must be {numeric_form(form)}, got "
                             f"{as_sent(value)}")
        if largest_magnitude(value) > MAX_MODEL_PARAM:
            raise ValueError(f"model parameter '{key}' must lie within ±{MAX_MODEL_PARAM:g}")


def as_sent(value, limit: int = 60) -> str:
    """``value`` as the request's JSON wrote it (true, null, "0.9"), cut to ``limit``
    characters: Python's repr (True, None, '0.9') is not what the user sent."""
    try:
        text = json.dumps(value, ensure_ascii=False)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[:limit] + "…"


def short(value, limit: int = 60) -> str:
    """repr(value), cut to ``limit`` characters for an error message."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "…"


def counted(n: int, noun: str) -> str:
    """"1 iteration", "2 iterations": a count for a message."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def describe_params(params: tuple[Param, ...]) -> list[dict]:
    return [{"name": p.name, "default": p.default, "description": p.description, "unit": p.unit,
             **({"choices": list(p.choices)} if p.choices else {}),
             **({"many": True} if p.many else {}), **({"text": True} if p.text else {}),
             **({"flag": True} if p.flag else {})}
            for p in params]


@dataclass(frozen=True)
class ModelInstance:
    """A model with its parameters fixed: everything a solver needs.

    Attributes:
        name: model name.
        state_dim: length of the state vector.
        action_dim: length of the action vector.
        params: (k,) packed float64 parameter vector handed to the kernels.
        dynamics: Numba kernel with ``DYNAMICS_SIGNATURE``; None for a model defined by a
            discrete map alone (``core/models/slip_apex.py``: one step is one stride).
        running_cost: Numba kernel with ``COST_SIGNATURE``; None likewise.
        step: Numba kernel with ``STEP_SIGNATURE`` (RK4 over dt, returns ∫C dt).
        state_names, state_units, action_names, action_units: labels for axes.
        periodic: (state_dim,) axes that are angles wrapping at 2π by default.
        values: the resolved parameter values, JSON-ready.
        reference_dynamics: plain NumPy float64 ``f(X, U) -> dX/dt`` on (k, d) and (k, m)
            arrays, written from the equations independently of the kernel; the
            tests' oracle and the benchmarks' baseline.
        reference_cost: plain NumPy ``C(X, U) -> (k,)``, likewise.
        state_bounds, action_bounds: ((lower...), (upper...)) of a sensible first grid
            and action box, offered as defaults by the dashboard.
    """

    name: str
    state_dim: int
    action_dim: int
    params: np.ndarray
    dynamics: Callable | None
    running_cost: Callable | None
    step: Callable
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    action_names: tuple[str, ...]
    action_units: tuple[str, ...]
    periodic: tuple[bool, ...]
    values: dict = field(default_factory=dict)
    reference_dynamics: Callable | None = None
    reference_cost: Callable | None = None
    state_bounds: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    action_bounds: tuple[tuple[float, ...], tuple[float, ...]] | None = None


@dataclass(frozen=True)
class Model:
    """A registered model: its parameters and how to turn them into a ``ModelInstance``.

    Attributes:
        name: registry key (``model.name`` in a job spec).
        description: one paragraph for users.
        params: the settable parameters with defaults.
        build: ``build(values: dict) -> ModelInstance``; raises ``ValueError`` on bad values.
    """

    name: str
    description: str
    params: tuple[Param, ...]
    build: Callable[[dict], ModelInstance]

    def resolve(self, values: dict | None = None) -> ModelInstance:
        """Fill defaults, reject unknown, non-finite or absurdly large parameters, build the
        instance."""
        full = fill_params(f"model '{self.name}'", self.params, values)
        for p in self.params:
            if not (p.text or p.choices) and largest_magnitude(full[p.name]) > MAX_MODEL_PARAM:
                raise ValueError(f"model '{self.name}': parameter '{p.name}' must lie within "
                                 f"±{MAX_MODEL_PARAM:g}")
        return self.build(full)

    def describe(self) -> dict:
        """JSON description for ``GET /v1/models``."""
        default = self.resolve({})
        return {
            "name": self.name,
            "description": self.description,
            "state_dim": default.state_dim,
            "action_dim": default.action_dim,
            "state_names": list(default.state_names),
            "state_units": list(default.state_units),
            "action_names": list(default.action_names),
            "action_units": list(default.action_units),
            "periodic": list(default.periodic),
            "state_bounds": _bounds(default.state_bounds),
            "action_bounds": _bounds(default.action_bounds),
            "params": describe_params(self.params),
        }


def _bounds(bounds) -> dict | None:
    return None if bounds is None else {"lower": list(bounds[0]), "upper": list(bounds[1])}
