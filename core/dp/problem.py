"""The description of a grid dynamic-programming problem and of its solution."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

import numpy as np

from core.grid import Grid
from core.models.base import ModelInstance


@dataclass(frozen=True)
class ActionSet:
    """Candidate actions tried at every state in every sweep.

    With ``samples == 0`` the candidates are the full grid spanned by
    ``lower``, ``upper`` and ``divisions`` (exhaustive search). With
    ``samples == K > 0`` each state draws K uniform actions in the box in every
    sweep (thesis Algorithm 1) and also re-evaluates the action it holds, so
    the backup never gets worse; the draws are a pure function of
    (seed, sweep, state), independent of thread count.

    Attributes:
        lower, upper: (m,) action bounds.
        divisions: (m,) grid points per action axis (exhaustive mode only).
        samples: K random samples per state and sweep; 0 for the grid.
        seed: seed of the random draws.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    divisions: tuple[int, ...] | None = None
    samples: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        m = len(self.lower)
        if m < 1 or len(self.upper) != m:
            raise ValueError("action lower and upper must have the same, non-zero length")
        for i in range(m):
            if not (np.isfinite(self.lower[i]) and np.isfinite(self.upper[i])):
                raise ValueError(f"action axis {i}: bounds must be finite")
            if self.lower[i] > self.upper[i]:
                raise ValueError(f"action axis {i}: lower ({self.lower[i]}) is above upper ({self.upper[i]})")
        if self.samples < 0:
            raise ValueError("samples must be >= 0")
        if self.samples == 0:
            if self.divisions is None or len(self.divisions) != m:
                raise ValueError("exhaustive actions need 'divisions', one per action axis")
            if any(int(n) != n or n < 1 for n in self.divisions):
                raise ValueError("action divisions must be integers >= 1")

    @property
    def dim(self) -> int:
        return len(self.lower)

    def table(self) -> np.ndarray:
        """(n_actions, m) the exhaustive candidates; (0, m) in sampling mode.

        An axis with one division uses the midpoint of its bounds.
        """
        if self.samples:
            return np.zeros((0, self.dim))
        axes = [np.array([(lo + hi) / 2]) if n == 1 else np.linspace(lo, hi, int(n))
                for lo, hi, n in zip(self.lower, self.upper, self.divisions)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1).astype(np.float64)

    @property
    def candidates_per_state(self) -> int:
        return self.samples + 1 if self.samples else math.prod(int(n) for n in self.divisions)


@dataclass(frozen=True)
class DiscountedCost:
    """V(x) = min_u [ C(x,u)·dt + γ V(f(x,u,dt)) ]  (Stilman eq. 1–3).

    Attributes:
        gamma: discount per step of length dt, in (0, 1).
        outside_value: value given to a step that leaves a non-periodic axis;
            None clamps the arrival point onto the grid box instead.
    """

    gamma: float
    outside_value: float | None = None

    def __post_init__(self) -> None:
        if not 0.0 < self.gamma < 1.0:
            raise ValueError(f"gamma must be in (0, 1), got {self.gamma}")
        if self.outside_value is not None and not np.isfinite(self.outside_value):
            raise ValueError("outside_value must be finite")


@dataclass(frozen=True)
class MinTimeCost:
    """Minimum time to reach the box [target_lower, target_upper], Kruzkov form.

    v = 1 − e^(−T); v = 0 on the target; a step leaving the domain gets v = 1
    (thesis eq. 3.6–3.8).
    """

    target_lower: tuple[float, ...]
    target_upper: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.target_lower) != len(self.target_upper):
            raise ValueError("target lower and upper must have the same length")
        for lo, hi in zip(self.target_lower, self.target_upper):
            if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
                raise ValueError("target bounds must be finite with lower <= upper")


Cost = Union[DiscountedCost, MinTimeCost]


@dataclass(frozen=True)
class DPProblem:
    """A full DP problem.

    Attributes:
        model: the model with its parameters fixed.
        grid: state grid; its dimension equals ``model.state_dim``.
        actions: candidate actions; their dimension equals ``model.action_dim``.
        cost: discounted or minimum-time.
        dt: step of every backup, seconds (the thesis's Δt by default).
        substeps: RK4 sub-steps inside one dt.
        tolerance: stop when max |V_new − V_old| falls below it.
        max_iterations: stop after this many sweeps even if not converged.
        basin_epsilon: a state is in the basin when v < 1 − basin_epsilon (min-time).
        cache_transitions: precompute f̂(x, u) for the exhaustive candidates
            (Stilman's cached model); None lets the solver decide by memory.
    """

    model: ModelInstance
    grid: Grid
    actions: ActionSet
    cost: Cost
    dt: float = 0.01
    substeps: int = 1
    tolerance: float = 1e-6
    max_iterations: int = 10_000
    basin_epsilon: float = 1e-4
    cache_transitions: bool | None = None

    def __post_init__(self) -> None:
        if self.grid.ndim != self.model.state_dim:
            raise ValueError(f"grid has {self.grid.ndim} dimensions but model "
                             f"'{self.model.name}' has {self.model.state_dim} states")
        if self.actions.dim != self.model.action_dim:
            raise ValueError(f"actions have {self.actions.dim} dimensions but model "
                             f"'{self.model.name}' has {self.model.action_dim} inputs")
        if isinstance(self.cost, MinTimeCost) and len(self.cost.target_lower) != self.grid.ndim:
            raise ValueError(f"target has {len(self.cost.target_lower)} dimensions, "
                             f"grid has {self.grid.ndim}")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError("dt must be positive")
        if self.substeps < 1:
            raise ValueError("substeps must be >= 1")
        if not (np.isfinite(self.tolerance) and self.tolerance > 0):
            raise ValueError("tolerance must be positive")
        if self.max_iterations < 1:
            raise ValueError("max_iterations must be >= 1")
        if not 0 < self.basin_epsilon < 1:
            raise ValueError("basin_epsilon must be in (0, 1)")

    @property
    def min_time(self) -> bool:
        return isinstance(self.cost, MinTimeCost)

    def backup_constants(self) -> tuple[int, float, float, int]:
        """(min_time, gamma, outside_value, clamp) as the kernels take them."""
        if self.min_time:
            return 1, 0.0, 0.0, 0
        outside = self.cost.outside_value
        return 0, self.cost.gamma, 0.0 if outside is None else outside, int(outside is None)


@dataclass
class SweepProgress:
    """Reported after every sweep.

    Attributes:
        iteration: sweeps done so far.
        residual: max-norm change of the value table in the last sweep.
        elapsed_s: wall time since the solve started.
        eta_s: estimated seconds to convergence (None until it can be guessed).
        value, policy: the current tables (views; copy before keeping them).
    """

    iteration: int
    residual: float
    elapsed_s: float
    eta_s: float | None
    value: np.ndarray
    policy: np.ndarray


@dataclass
class DPResult:
    """The solution of a DP problem.

    Attributes:
        value: grid.shape float32 value table (Kruzkov v for min-time).
        policy: grid.shape + (m,) float32 action per state.
        basin: grid.shape uint8, 1 where the target is reached in finite time
            (v < 1 − basin_epsilon); min-time only, else None.
        time: grid.shape float32 T = −ln(1 − v), inf outside the basin (min-time only).
        iterations: sweeps run.
        residual: final max-norm change.
        residual_floor: the least change the float32 table can show at its largest value
            (one unit in its last place); a residual at or below it is rounding.
        converged: residual < tolerance, or the residual stopped falling at residual_floor
            or below (no sweep can bring it under a tolerance below the floor).
        wall_s: solve time in seconds, transition caching included.
        backups: state-action evaluations performed.
        cached_transitions: whether f̂ was cached.
    """

    value: np.ndarray
    policy: np.ndarray
    basin: np.ndarray | None
    time: np.ndarray | None
    iterations: int
    residual: float
    residual_floor: float
    converged: bool
    wall_s: float
    backups: int
    cached_transitions: bool

    @property
    def backups_per_s(self) -> float:
        return self.backups / self.wall_s if self.wall_s > 0 else 0.0


class SolveCancelled(Exception):
    """Raised by ``solve`` when its ``should_stop`` callback returns True."""


class SolveDiverged(ArithmeticError):
    """Raised by ``solve`` when a value becomes infinite or NaN."""
