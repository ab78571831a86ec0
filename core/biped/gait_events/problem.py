"""The discrete gait-event DP of the biped spring-mass model (thesis Sec. 3.5.2, Table 3.2).

One value table per gait event of ``core.models.smm.event_map``, addressed by one flat index
(FA first, then SSI, then SSA):

    FA (z, ẋ)     SSI (α, l, ẋ, ż)     SSA (α, l, ẋ)

A node's control, chosen by random sampling as in Algorithm 1, holds until the next event.
The target is a box around (z, ẋ, ż) of the mass, as for the continuous-time problem; with
the default targets only SSI nodes lie in it (the apexes have ż = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.biped.problem import TableLayout, Target, result_bytes, round_bytes
from core.grid import Grid
from core.models import smm
from core.models.smm import event_costs
from core.models.smm.event_map import FA, SSA, SSI, SURFACE_DIM, SURFACES

AXES = (("z", "x_dot"), ("alpha", "leg", "x_dot", "z_dot"), ("alpha", "leg", "x_dot"))
UNITS = (("m", "m/s"), ("rad", "m", "m/s", "m/s"), ("rad", "m", "m/s"))
DIMS = np.array(SURFACE_DIM, dtype=np.int64)
# policy columns: stiffness of the stance and of the landing leg (m g / l0), damping
# (m g / l0 per m/s), landing angle (rad); NaN where a surface has no such control
POLICY_COLUMNS = ("k_stance", "k_swing", "damping", "landing_angle")
POLICY_UNITS = ("m g / l0", "m g / l0", "m g / l0 per m/s", "rad")
# the controls each surface lacks (``kernels.draw`` leaves them NaN): a flight apex only
# places the landing leg, a single-support start has no swing leg to stiffen or place
UNUSED_CONTROLS = {FA: (0, 1, 2), SSI: (1, 3), SSA: ()}


def table_3_2_grids(apex_z=(0.97, 1.15, 19), alpha_deg=(76.0, 100.0, 25), leg=(0.94, 1.0, 7),
                    x_dot=(-0.2, 3.2, 35), z_dot=(-1.2, 0.6, 19)) -> tuple[Grid, Grid, Grid]:
    """The FA, SSI and SSA grids from (lower, upper, divisions) per axis; bounds: Table 3.2.

    Table 3.2 gives neither divisions nor flight-apex heights: these put 1° on α, 1 cm on l
    and z and 0.1 m/s on the speeds, and the apexes from the lowest touchdown height
    (l0 sin 76°) up to 1.15 m.
    """
    a = (np.radians(alpha_deg[0]), np.radians(alpha_deg[1]), alpha_deg[2])
    boxes = ((apex_z, x_dot), (a, leg, x_dot, z_dot), (a, leg, x_dot))
    return tuple(Grid.create([b[0] for b in box], [b[1] for b in box], [b[2] for b in box])
                 for box in boxes)


@dataclass(frozen=True)
class GaitEventProblem(TableLayout):
    """A gait-event DP.

    Attributes:
        params: the model's packed parameters (``smm.params``; its damping is a control here).
        grids: (FA, SSI, SSA) grids.
        target: the target box.
        cost: packed event-cost weights (``smm.event_costs.weights``).
        stiffness: (lower, upper) leg stiffness in m g / l0 (Table 3.2: 20–60).
        damping: (lower, upper) b in m g / l0 per m/s (b < 0 dissipates).
        landing_angle: (lower, upper) swing-leg landing angle in rad (default: Table 3.2's α).
        step: RK4 step between events (s).
        max_interval: longest time from one event to the next before the sample fails (s).
        min_leg_length: shortest a stance leg may get between events (m; default: the
            single-support grid's lowest leg length, Table 3.2's 0.94 m).
        samples: random controls per node and improvement sweep.
        seed, evaluation_sweeps, fail_value, tolerance, max_rounds, basin_epsilon: as for
            ``BipedProblem``.
    """

    params: np.ndarray
    grids: tuple[Grid, Grid, Grid]
    target: Target
    cost: np.ndarray = field(default_factory=lambda: event_costs.weights("time"))
    stiffness: tuple[float, float] = (20.0, 60.0)
    damping: tuple[float, float] = (-10.0, 10.0)
    landing_angle: tuple[float, float] | None = None
    step: float = 0.005
    max_interval: float = 2.0
    min_leg_length: float | None = None
    samples: int = 4
    seed: int = 0
    evaluation_sweeps: int = 10
    fail_value: float = 1.0
    tolerance: float = 1e-5
    max_rounds: int = 500
    basin_epsilon: float = 1e-4

    def __post_init__(self) -> None:
        if self.landing_angle is None:
            ssi = self.grids[SSI]
            object.__setattr__(self, "landing_angle", (ssi.lower[0], ssi.upper[0]))
        if self.min_leg_length is None:
            object.__setattr__(self, "min_leg_length", self.grids[SSI].lower[1])
        validate(self)

    def control_bounds(self) -> np.ndarray:
        """(4, 2) lower and upper bound of each control in SI units (``event_map`` order);
        damping scales like stiffness, N·s/m² per m g / l0 per m/s."""
        k = np.array(self.stiffness) * self.stiffness_scale()
        b = np.array(self.damping) * self.stiffness_scale()
        return np.array([k, k, b, self.landing_angle], dtype=np.float64)

    def target_mask(self) -> np.ndarray:
        """(size,) uint8, 1 on nodes whose (z, ẋ, ż) lies in the target box."""
        return np.concatenate([_surface_target(q, g, self.target)
                               for q, g in enumerate(self.grids)]).astype(np.uint8)

    def table_bytes(self) -> int:
        """Bytes of the solve's arrays at their peak: value, return values, policy, target and
        arrivals, held to the end, and beside them the larger of a round's and the result's
        (``core.biped.problem.round_bytes``, ``result_bytes``)."""
        per_state = 4 * 2 + 4 * 4 + 1 + (1 + 4 * 5 + 4 + 4)
        return self.size * (per_state + max(round_bytes(), result_bytes(self.cost)))


def surface_coordinates(q: int, grid: Grid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z, ẋ, ż) of the mass at every node of surface ``q``, broadcast to the grid's shape."""
    ax = np.meshgrid(*[grid.axis(i) for i in range(grid.ndim)], indexing="ij")
    if q == FA:
        return ax[0], ax[1], np.zeros(grid.shape)
    z = ax[1] * np.sin(ax[0])
    return z, ax[2], ax[3] if q == SSI else np.zeros(grid.shape)


def _surface_target(q: int, grid: Grid, t: Target) -> np.ndarray:
    eps = 1e-12
    z, x_dot, z_dot = surface_coordinates(q, grid)
    return ((np.abs(z - t.z) <= t.tol_z + eps) & (np.abs(x_dot - t.x_dot) <= t.tol_x_dot + eps)
            & (np.abs(z_dot - t.z_dot) <= t.tol_z_dot + eps)).ravel()


def validate(problem: GaitEventProblem) -> None:
    """Raise ValueError for a problem whose grids, controls, target or settings cannot work."""
    l0 = problem.params[smm.LEG]
    for q, g in enumerate(problem.grids):
        if g.ndim != SURFACE_DIM[q]:
            raise ValueError(f"the {SURFACES[q]} grid needs {SURFACE_DIM[q]} axes {AXES[q]}")
    apex, ssi, ssa = problem.grids
    if apex.lower[0] <= 0:
        raise ValueError("flight-apex heights must be above the ground (z > 0)")
    for grid in (ssi, ssa):
        if not 0 < grid.lower[0] < grid.upper[0] < np.pi:
            raise ValueError("leg angles must lie strictly between 0° and 180°")
        if grid.lower[1] <= 0:
            raise ValueError("the single-support leg length must be positive")
        if grid.upper[1] > l0 + 1e-12:
            raise ValueError(f"the single-support leg length may not exceed the leg's rest "
                             f"length l0 = {l0} m (upper bound {grid.upper[1]} m)")
    a_lo, a_hi = problem.landing_angle
    if not 0 < a_lo <= a_hi < np.pi:
        raise ValueError("landing angles must satisfy 0 < lower <= upper < 180°")
    for name, (lo, hi) in (("stiffness", problem.stiffness), ("damping", problem.damping)):
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise ValueError(f"{name} bounds must be finite with lower <= upper")
    if not 0 <= problem.min_leg_length < l0:
        raise ValueError(f"min_leg_length must lie in [0, l0 = {l0} m)")
    if problem.stiffness[0] <= 0:
        raise ValueError("stiffness bounds must be positive (units of m g / l0)")
    if not (problem.step > 0 and problem.max_interval > problem.step):
        raise ValueError("step must be positive and max_interval longer than one step")
    _check_round_length(problem)
    if problem.samples < 1 or problem.evaluation_sweeps < 0 or problem.max_rounds < 1:
        raise ValueError("samples and max_rounds must be >= 1, evaluation_sweeps >= 0")
    if not problem.fail_value > 0 or not problem.tolerance > 0:
        raise ValueError("fail_value and tolerance must be positive")
    _check_target(problem)


def _check_round_length(problem: GaitEventProblem) -> None:
    """An improvement sweep runs as one kernel call, with no look at a cancel inside it: hold
    it to the DP solver's bound on model steps between two checks."""
    from core.dp.solver import MAX_SWEEP_STEPS

    per_draw = problem.max_interval / problem.step       # may overflow to inf
    steps = problem.size * problem.samples * per_draw
    if not steps <= MAX_SWEEP_STEPS:
        raise ValueError(f"up to {steps:.3g} RK4 steps would run between two checks for a "
                         f"cancel (nodes {problem.size:,} × samples {problem.samples} × "
                         f"max_interval / step {per_draw:.3g}); at most {MAX_SWEEP_STEPS:,}: use "
                         "a longer step, a shorter max_interval, fewer samples or fewer nodes")


def _check_target(problem: GaitEventProblem) -> None:
    t = problem.target
    if min(t.tol_z, t.tol_x_dot, t.tol_z_dot) < 0:
        raise ValueError("target tolerances must be >= 0")
    ssi = problem.grids[SSI]
    for name, value, lo, hi in (("x_dot", t.x_dot, ssi.lower[2], ssi.upper[2]),
                                ("z_dot", t.z_dot, ssi.lower[3], ssi.upper[3])):
        if not lo <= value <= hi:
            raise ValueError(f"target {name} = {value} lies outside the grid [{lo}, {hi}]")
    if not problem.target_mask().any():
        raise ValueError("the target box contains no node of any gait-event grid; widen its "
                         "tolerances or move it onto the grids")


__all__ = ["AXES", "DIMS", "GaitEventProblem", "POLICY_COLUMNS", "UNITS", "surface_coordinates",
           "table_3_2_grids", "validate"]
