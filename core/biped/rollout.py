"""Rolling out a solved biped policy from any state (thesis Sec. 3.5.1, Fig. 3.5).

Each control horizon Δt: the stance stiffnesses are the policy interpolated (multilinear) at
the current state. A swing foot goes down at the time that minimises the value of placing it,
composed with the cost of waiting until then,

    J(t) = cost(0, t) + e^(−μ t) V_{q+1}(state at t with the foot down),

scanned every ``SCAN_S`` over the next ``LOOKAHEAD_S`` of the motion with the foot held up.
Where the scan's minimum falls inside the current horizon the foot is placed then. This is
where the value with the foot down meets the swing phase's own value (the crossing of Sec.
3.5.1: at the optimal time, placing achieves the swing value), found without comparing two
interpolated tables whose difference is below their interpolation error. No placement is
tried within ``min_phase_time`` of the last phase change (Sec. 3.4.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from core.biped.problem import BipedProblem
from core.biped.solver import BipedResult
from core.interpolation import interpolate, locate
from core.models.smm.dynamics import DOUBLE, FALLEN, LEG, MAX_EVENTS, TOUCHDOWN, leg_force, touch_down
from core.models.smm.encoding import decode, encode
from core.models.smm.costs import MU_T
from core.models.smm.simulation import advance

EVENT_TOUCHDOWN, EVENT_TAKEOFF = 0, 1
LOOKAHEAD_S, SCAN_S = 0.3, 0.002
_NO_PERIODIC = np.zeros(5, dtype=np.int64)


@njit(cache=True, error_model="numpy")
def _lookup(table, q, cur, c, lowers, spacings, ns, strides, offsets, clamp, scratch, offs):
    """Interpolated ``table`` of phase q at the state; NaN when off the grid (clamp 0)."""
    d = q + 3
    e, pos, frac = scratch[0], scratch[1], scratch[2]
    encode(q, cur, c[1:3], e[:d])
    if not locate(e[:d], lowers[q, :d], spacings[q, :d], ns[q, :d], _NO_PERIODIC[:d], clamp,
                  pos[:d]):
        return np.nan
    return interpolate(table[offsets[q]:offsets[q + 1]], pos[:d], ns[q, :d], _NO_PERIODIC[:d],
                       strides[q, :d], frac[:d], offs[:d])


@njit(cache=True, error_model="numpy")
def _placed_value(value, cur, c, p, grids, scratch, offs, placed):
    """V of the next phase with the swing foot put down now at rest length; NaN if it cannot."""
    lowers, spacings, ns, strides, offsets = grids
    q = int(c[0])
    if q >= DOUBLE or cur[1] >= p[LEG]:
        return np.nan
    for i in range(5):
        placed[i] = c[i]
    touch_down(placed, cur[0] + np.sqrt(p[LEG] ** 2 - cur[1] ** 2), 0.0)
    return _lookup(value, q + 1, cur, placed, lowers, spacings, ns, strides, offsets, 0,
                   scratch, offs)


@njit(cache=True, error_model="numpy")
def _best_placement(value, cur, c, u, p, w, grids, scratch, offs, work, log):
    """Time from now (s) that minimises J(t) over the look-ahead; −1 when no placement fits."""
    probe, probe_c, placed = np.empty(4), np.empty(5), np.empty(5)
    probe[:] = cur
    probe_c[:] = c
    best_t, best, elapsed, paid = -1.0, np.inf, 0.0, 0.0
    for k in range(int(round(LOOKAHEAD_S / SCAN_S)) + 1):
        if k > 0:
            q, cost = advance(probe, probe_c, u, p, SCAN_S, 1, w, work, log)
            paid += np.exp(-w[MU_T] * elapsed) * cost
            elapsed += SCAN_S
            if q != c[0]:  # a takeoff or a fall ends the scan
                break
        v = _placed_value(value, probe, probe_c, p, grids, scratch, offs, placed)
        if not np.isnan(v) and paid + np.exp(-w[MU_T] * elapsed) * v < best:
            best, best_t = paid + np.exp(-w[MU_T] * elapsed) * v, elapsed
    return best_t


@njit(cache=True, error_model="numpy")
def _stiffness(pol0, pol1, cur, c, k_scale, grids, scratch, offs, u):
    """Set the stance slots' stiffnesses in ``c`` and ``u`` from the policy (double
    support's table holds trailing, leading)."""
    lowers, spacings, ns, strides, offsets = grids
    q = int(c[0])
    if q == 0:
        return
    k0 = _lookup(pol0, q, cur, c, lowers, spacings, ns, strides, offsets, 1, scratch, offs)
    k1 = _lookup(pol1, q, cur, c, lowers, spacings, ns, strides, offsets, 1, scratch, offs)
    if q == DOUBLE and c[1] > c[2]:  # slot 0 is the leading foot
        k0, k1 = k1, k0
    u[0], u[1] = k0 * k_scale, k1 * k_scale
    c[3], c[4] = u[0], u[1]


@njit(cache=True, error_model="numpy")
def _record(row, t, cur, c, p, out_t, out_s, out_phase, out_force, out_feet):
    out_t[row] = t
    for i in range(4):
        out_s[row, i] = cur[i]
    n = int(c[0])
    out_phase[row] = n
    for i in range(2):
        out_feet[row, i] = c[1 + i] if i < n else np.nan
        out_force[row, i] = (leg_force(cur[0] - c[1 + i], cur[1], cur[2], cur[3], c[3 + i], p)
                             if i < n else 0.0)


@njit(cache=True, error_model="numpy")
def _in_target(cur, box):
    return (abs(cur[1] - box[0]) <= box[3] and abs(cur[2] - box[1]) <= box[4]
            and abs(cur[3] - box[2]) <= box[5])


@njit(cache=True, error_model="numpy")
def run(value, pol0, pol1, p, w, grids, box, dt, substeps, min_phase_time, k_scale, c, cur, duration, out_t, out_s, out_phase, out_force, out_feet, events):
    """Roll out for ``duration`` s from state ``cur`` with contacts ``c`` (both in place), in
    horizons of dt, each cut short where a foot is placed.

    Rows go to out_* (at most 2·⌈duration/dt⌉ + 1: a placement adds one), events to
    ``events`` (time, kind, foot x). Returns (rows, events, time the target box was first
    reached or NaN, fell).
    """
    scratch, offs = np.empty((3, 5)), np.empty(5, dtype=np.int64)
    u, work, log = np.array([0.0, 0.0, np.pi / 2, np.inf]), np.empty((7, 4)), np.empty((MAX_EVENTS, 2))
    t, last_switch, reached, fell = 0.0, -np.inf, np.nan, False
    row, n_events = 0, 0
    _record(row, t, cur, c, p, out_t, out_s, out_phase, out_force, out_feet)
    row += 1
    while t < duration - 1e-9 * dt and row < out_t.shape[0]:
        if _in_target(cur, box) and np.isnan(reached):
            reached = t
        _stiffness(pol0, pol1, cur, c, k_scale, grids, scratch, offs, u)
        horizon, placing = min(dt, duration - t), False
        if t - last_switch >= min_phase_time and int(c[0]) < DOUBLE:
            when = _best_placement(value, cur, c, u, p, w, grids, scratch, offs, work, log)
            if 0.0 <= when < horizon:
                horizon, placing = when, True
        if horizon > 0.0:
            q = advance(cur, c, u, p, horizon, max(1, int(np.ceil(substeps * horizon / dt))), w,
                        work, log)[0]
            for k in range(MAX_EVENTS):
                if not np.isnan(log[k, 0]) and n_events < events.shape[0]:
                    events[n_events, 0] = t + log[k, 0]
                    events[n_events, 1] = EVENT_TAKEOFF if log[k, 1] != TOUCHDOWN else EVENT_TOUCHDOWN
                    events[n_events, 2] = np.nan
                    n_events += 1
                    last_switch = t + log[k, 0]
            t += horizon
            if q == FALLEN:
                fell = True
                break
        if placing:  # the foot goes down now
            touch_down(c, cur[0] + np.sqrt(p[LEG] ** 2 - cur[1] ** 2), 0.0)
            if n_events < events.shape[0]:
                events[n_events, 0], events[n_events, 1] = t, EVENT_TOUCHDOWN
                events[n_events, 2] = c[int(c[0])]
                n_events += 1
            last_switch = t
        _record(row, t, cur, c, p, out_t, out_s, out_phase, out_force, out_feet)
        row += 1
    if _in_target(cur, box) and np.isnan(reached):
        reached = t
    return row, n_events, reached, fell


@dataclass
class Rollout:
    """A rolled-out trajectory: rows at every horizon and placement, and its events."""

    time: np.ndarray        # (n,) s
    state: np.ndarray       # (n, 4) x, z, ẋ, ż
    phase: np.ndarray       # (n,) 0 flight, 1 single, 2 double
    leg_force: np.ndarray   # (n, 2) N, per stance slot
    feet: np.ndarray        # (n, 2) foot x per stance slot, NaN when free
    events: np.ndarray      # (m, 3) time, kind (0 touchdown, 1 takeoff), foot x
    reached_at: float       # s, NaN when the target box was never reached
    fell: bool

    def summary(self) -> dict:
        return {"duration_s": float(self.time[-1]), "reached_target": bool(np.isfinite(self.reached_at)),
                "reached_at_s": float(self.reached_at) if np.isfinite(self.reached_at) else None,
                "fell": self.fell, "touchdowns": int((self.events[:, 1] == EVENT_TOUCHDOWN).sum()),
                "takeoffs": int((self.events[:, 1] == EVENT_TAKEOFF).sum())}


class PolicyTables:
    """A solved biped policy flattened once for rollouts: value and the two stiffness columns.

    Built from a ``BipedResult`` (``from_result``) or from the per-phase arrays of a stored
    job (``value`` and ``policy`` tuples shaped like each phase's grid, policy with a
    trailing axis of 2).
    """

    def __init__(self, problem: BipedProblem, value, policy):
        self.problem = problem
        self.value = np.concatenate([np.ravel(v) for v in value]).astype(np.float32)
        flat = np.concatenate([np.reshape(p, (-1, 2)) for p in policy]).astype(np.float64)
        self.k0, self.k1 = np.ascontiguousarray(flat[:, 0]), np.ascontiguousarray(flat[:, 1])
        if self.value.size != problem.size or self.k0.size != problem.size:
            raise ValueError("the tables do not match the problem's grids")
        lowers, spacings, ns, strides = problem.kernel_arrays()
        self.grids = (lowers, spacings, ns, strides, problem.offsets)
        t = problem.target
        self.box = np.array([t.z, t.x_dot, t.z_dot, t.tol_z, t.tol_x_dot, t.tol_z_dot])

    @classmethod
    def from_result(cls, problem: BipedProblem, result: BipedResult) -> "PolicyTables":
        return cls(problem, result.value, result.policy)


def rollout(tables: PolicyTables, phase: int, encoding, duration: float = 3.0,
            min_phase_time: float = 0.05) -> Rollout:
    """Roll out the policy of ``tables`` for ``duration`` s from ``encoding`` of ``phase``."""
    problem = tables.problem
    e = np.asarray(encoding, dtype=np.float64)
    s, feet = np.empty(4), np.empty(2)
    if phase not in (0, 1, 2) or e.shape != (phase + 3,) or not decode(phase, e, problem.params, s, feet):
        raise ValueError(f"the start is not a feasible encoding of phase {phase}")
    steps = int(np.ceil(duration / problem.dt))
    c = np.array([float(phase), feet[0], feet[1], 0.0, 0.0])
    n = 2 * steps + 1
    out_t, out_s, out_phase = np.empty(n), np.empty((n, 4)), np.empty(n, dtype=np.int8)
    out_force, out_feet, events = np.empty((n, 2)), np.empty((n, 2)), np.empty((4 * steps, 3))
    rows, n_events, reached, fell = run(
        tables.value, tables.k0, tables.k1, problem.params, problem.cost, tables.grids,
        tables.box, problem.dt, problem.substeps, min_phase_time, problem.stiffness_scale(), c,
        s, float(duration), out_t, out_s, out_phase, out_force, out_feet, events)
    return Rollout(out_t[:rows], out_s[:rows], out_phase[:rows], out_force[:rows], out_feet[:rows],
                   events[:n_events], reached, bool(fell))
