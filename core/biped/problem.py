"""The continuous-time biped spring-mass DP problem (thesis Sec. 3.4.2, Table 3.1).

Three value tables, one per phase, on the duplicate-free encodings of
``core.models.smm.encoding``:

    FLIGHT (z, ẋ, ż)   SINGLE (α, l, ẋ, ż)   DOUBLE (l_lead, l_trail, d, ẋ, ż)

addressed by one flat index (flight first). The target is a box around a point
(z, ẋ, ż) of the mass, reached in any phase.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.grid import Grid
from core.models import smm
from core.models.smm import costs

PHASES = ("flight", "single", "double")
AXES = (("z", "x_dot", "z_dot"), ("alpha", "leg", "x_dot", "z_dot"),
        ("leg_lead", "leg_trail", "step", "x_dot", "z_dot"))
UNITS = (("m", "m/s", "m/s"), ("rad", "m", "m/s", "m/s"), ("m", "m", "m", "m/s", "m/s"))
MAX_DIM = 5


def table_3_1_grids(flight_z=(0.6, 1.2, 31), alpha_deg=(40.0, 140.0, 51), leg=(0.8, 1.0, 21),
                    step=(0.25, 1.30, 36), x_dot=(-1.0, 4.0, 26),
                    z_dot=(-2.0, 2.0, 21)) -> tuple[Grid, Grid, Grid]:
    """The phase grids from (lower, upper, divisions) per axis; defaults: thesis Table 3.1.

    Table 3.1 gives no flight height range; 0.6–1.2 m covers every takeoff from its
    single-support box (z = l0 sin α) and the apex of a 2 m/s rise.
    """
    a = (np.radians(alpha_deg[0]), np.radians(alpha_deg[1]), alpha_deg[2])
    boxes = ((flight_z, x_dot, z_dot), (a, leg, x_dot, z_dot), (leg, leg, step, x_dot, z_dot))
    return tuple(Grid.create([b[0] for b in box], [b[1] for b in box], [b[2] for b in box])
                 for box in boxes)


@dataclass(frozen=True)
class Target:
    """The box |z − z*| ≤ tol_z, |ẋ − ẋ*| ≤ tol_x_dot, |ż − ż*| ≤ tol_z_dot (any phase)."""

    z: float
    x_dot: float
    z_dot: float
    tol_z: float = 0.03
    tol_x_dot: float = 0.1
    tol_z_dot: float = 0.1


WALKING = Target(z=0.92, x_dot=1.2, z_dot=0.4)   # thesis Fig. 3.7
RUNNING = Target(z=0.95, x_dot=3.0, z_dot=-1.0)  # thesis Fig. 3.6


class TableLayout:
    """What the biped DPs share: several grids' tables in one flat array (needs ``grids`` and
    ``params``)."""

    @property
    def sizes(self) -> tuple[int, ...]:
        return tuple(g.size for g in self.grids)

    @property
    def size(self) -> int:
        return sum(self.sizes)

    @property
    def offsets(self) -> np.ndarray:
        """(tables + 1,) first flat index of each table, then the total."""
        return np.concatenate([[0], np.cumsum(self.sizes)]).astype(np.int64)

    def kernel_arrays(self):
        """(lowers, spacings, ns, strides) as (tables, 5) arrays padded past each grid's axes."""
        return stacked_kernel_arrays(self.grids)

    def stiffness_scale(self) -> float:
        """N/m per unit of m g / l0."""
        return self.params[smm.MASS] * self.params[smm.GRAVITY] / self.params[smm.LEG]


@dataclass(frozen=True)
class BipedProblem(TableLayout):
    """A continuous-time biped DP (thesis Algorithm 1 with interleaved policy evaluation).

    Attributes:
        params: the model's packed parameters (``smm.params``).
        grids: (flight, single, double) grids.
        target: the min-time target box.
        cost: packed cost weights (``smm.costs.weights``).
        stiffness: (lower, upper) leg stiffness in units of m g / l0 (Table 3.1: 10–90).
        dt, substeps: control horizon and RK4 steps per horizon (thesis: 10 ms).
        samples: random stiffness draws per state and improvement sweep (Algorithm 1: 1).
        seed: seed of the draws.
        evaluation_sweeps: policy-evaluation sweeps after each improvement sweep (Sec. 3.4.4).
        switch_threshold: value a foot placement must gain over staying in the phase (Sec. 3.4.4).
        fail_value: value of leaving the grid or falling (eq. 3.8: 1 for minimum time).
        tolerance: convergence threshold on the mean absolute change of a round.
        max_rounds: limit on improvement sweeps.
        basin_epsilon: a state is in the basin when its value is below fail_value·(1 − ε).
    """

    params: np.ndarray
    grids: tuple[Grid, Grid, Grid]
    target: Target
    cost: np.ndarray = field(default_factory=lambda: costs.weights("time"))
    stiffness: tuple[float, float] = (10.0, 90.0)
    dt: float = smm.DEFAULT_DT
    substeps: int = 2
    samples: int = 1
    seed: int = 0
    evaluation_sweeps: int = 10
    switch_threshold: float = 0.0
    fail_value: float = 1.0
    tolerance: float = 1e-5
    max_rounds: int = 2000
    basin_epsilon: float = 1e-4

    def __post_init__(self) -> None:
        validate(self)

    def target_mask(self) -> np.ndarray:
        """(size,) uint8, 1 on nodes whose (z, ẋ, ż) lies in the target box."""
        return np.concatenate([_phase_target(q, g, self.target)
                               for q, g in enumerate(self.grids)]).astype(np.uint8)

    def table_bytes(self) -> int:
        """Bytes of the solve's arrays at their peak: value, policy, target and arrival cache,
        held to the end, and beside them the larger of a round's (``round_bytes``) and the
        result's (``result_bytes``)."""
        per_state = 4 + 4 * 2 + 1 + (1 + 4 * MAX_DIM + 4 + 4)
        return self.size * (per_state + max(round_bytes(), result_bytes(self.cost)))


def round_bytes() -> int:
    """Per node, what ``solver.iterate`` holds beside the tables a solve keeps: the second
    value table, a round's ``before`` and its |change| (float32)."""
    return 4 * 3


def result_bytes(cost: np.ndarray) -> int:
    """Per node, what ``solver.result`` builds: the basin mask and, for a minimum-time cost,
    the float64 -log1p(-V) beside np.where's float64 and the float32 time. Uncounted (the
    estimate had 5 bytes), a phase solve peaked at 63 bytes a node against 51 (1.24 times),
    a gait-event solve at 75 against 58."""
    return 1 + (8 + 8 + 4 if int(cost[0]) == 0 else 0)


def stacked_kernel_arrays(grids):
    """(lowers, spacings, ns, strides) of several grids as (tables, MAX_DIM) arrays, padded
    past each grid's axes, for kernels that address them by table number."""
    t = len(grids)
    lowers, spacings = np.zeros((t, MAX_DIM)), np.ones((t, MAX_DIM))
    ns, strides = np.ones((t, MAX_DIM), dtype=np.int64), np.zeros((t, MAX_DIM), dtype=np.int64)
    for q, g in enumerate(grids):
        lower, spacing, n, _, stride = g.kernel_arrays()
        d = g.ndim
        lowers[q, :d], spacings[q, :d], ns[q, :d], strides[q, :d] = lower, spacing, n, stride
    return lowers, spacings, ns, strides


def heights(q: int, grid: Grid) -> np.ndarray:
    """Height z of the mass at every node of phase ``q``, shaped to broadcast on ``grid``."""
    ax = [grid.axis(i) for i in range(grid.ndim)]
    if q == smm.FLIGHT:
        z = ax[0]
    elif q == smm.SINGLE:
        z = np.sin(ax[0])[:, None] * ax[1][None, :]
    else:
        lead, trail, d = np.meshgrid(ax[0], ax[1], ax[2], indexing="ij")
        along = (trail ** 2 - lead ** 2 + d ** 2) / (2 * d)
        z = np.sqrt(np.maximum(trail ** 2 - along ** 2, 0.0))
    return z.reshape(z.shape + (1, 1))


def _phase_target(q: int, grid: Grid, t: Target) -> np.ndarray:
    eps = 1e-12
    vx, vz = grid.axis(grid.ndim - 2), grid.axis(grid.ndim - 1)
    mask = ((np.abs(heights(q, grid) - t.z) <= t.tol_z + eps)
            & (np.abs(vx - t.x_dot) <= t.tol_x_dot + eps)[:, None]
            & (np.abs(vz - t.z_dot) <= t.tol_z_dot + eps)[None, :])
    return mask.ravel()


def validate(problem: BipedProblem) -> None:
    """Raise ValueError for a problem whose grids, target or settings cannot be solved."""
    p, (flight, single, double) = problem.params, problem.grids
    l0 = p[smm.LEG]
    for q, g in enumerate(problem.grids):
        if g.ndim != smm.ENCODING_DIM[q]:
            raise ValueError(f"the {PHASES[q]} grid needs {smm.ENCODING_DIM[q]} axes {AXES[q]}")
    if flight.lower[0] <= 0:
        raise ValueError("flight heights must be above the ground (z > 0)")
    if not 0 < single.lower[0] < single.upper[0] < np.pi:
        raise ValueError("single-support leg angles must lie strictly between 0° and 180°")
    for name, lo, hi in (("single-support leg length", single.lower[1], single.upper[1]),
                         ("double-support leg length", min(double.lower[:2]), max(double.upper[:2]))):
        if lo <= 0:
            raise ValueError(f"the {name} must be positive")
        if hi > l0 + 1e-12:
            raise ValueError(f"the {name} may not exceed the leg's rest length l0 = {l0} m "
                             f"(upper bound {hi} m)")
    _check_triangle(double)
    _check_settings(problem)
    _check_target(problem)


def _check_triangle(double: Grid) -> None:
    """Every (l_lead, l_trail, d) in the box must obey the strict triangle inequality."""
    (lead_lo, trail_lo, d_lo), (lead_hi, trail_hi, d_hi) = double.lower[:3], double.upper[:3]
    widest = max(lead_hi - trail_lo, trail_hi - lead_lo)
    if not d_lo > widest:
        raise ValueError(f"double-support bounds violate the triangle inequality: the shortest "
                         f"step ({d_lo} m) must exceed the largest leg-length difference "
                         f"({widest:.4g} m)")
    if not d_hi < lead_lo + trail_lo:
        raise ValueError(f"double-support bounds violate the triangle inequality: the longest "
                         f"step ({d_hi} m) must be shorter than the two shortest legs together "
                         f"({lead_lo + trail_lo:.4g} m)")


MAX_DT = 1.0     # s: a control horizon beyond it is no control at all


def _check_settings(problem: BipedProblem) -> None:
    k_lo, k_hi = problem.stiffness
    if not 0 < k_lo <= k_hi or not np.isfinite(k_hi):
        raise ValueError("stiffness bounds must satisfy 0 < lower <= upper (units of m g / l0)")
    if not (0 < problem.dt <= MAX_DT and problem.substeps >= 1):
        raise ValueError(f"dt must lie in (0, {MAX_DT:g}] s (the thesis: 0.01 s) and "
                         "substeps be >= 1")
    if problem.samples < 1 or problem.evaluation_sweeps < 0 or problem.max_rounds < 1:
        raise ValueError("samples and max_rounds must be >= 1, evaluation_sweeps >= 0")
    if problem.switch_threshold < 0 or not problem.fail_value > 0 or not problem.tolerance > 0:
        raise ValueError("switch_threshold must be >= 0; fail_value and tolerance positive")


def _check_target(problem: BipedProblem) -> None:
    t, (flight, single, _) = problem.target, problem.grids
    for name, value, lo, hi in (("x_dot", t.x_dot, flight.lower[1], flight.upper[1]),
                                ("z_dot", t.z_dot, flight.lower[2], flight.upper[2])):
        if not lo <= value <= hi:
            raise ValueError(f"target {name} = {value} lies outside the grid [{lo}, {hi}]")
    z_hi = max(flight.upper[0], problem.params[smm.LEG])
    if not 0 < t.z <= z_hi:
        raise ValueError(f"target z = {t.z} m lies outside the grid's heights (0, {z_hi}]")
    if min(t.tol_z, t.tol_x_dot, t.tol_z_dot) < 0:
        raise ValueError("target tolerances must be >= 0")
    if not problem.target_mask().any():
        raise ValueError("the target box contains no grid node; widen its tolerances")
