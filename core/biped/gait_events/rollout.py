"""Rolling out a solved gait-event policy (thesis Sec. 3.5.2, Fig. 3.8).

At each gait event the control is looked up among the stored controls of the grid cell
around the event state: each corner node's control is simulated to the next event and the
one with the least cost-plus-discounted-value is applied (the stored controls are sampled,
so their multilinear blend is not itself a sampled, checked control). The motion between
events is recorded at every RK4 step, in the same rows as a continuous-time rollout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.biped.gait_events.kernels import arrive
from core.biped.gait_events.problem import DIMS, GaitEventProblem
from core.biped.kernels import value_at
from core.biped.rollout import EVENT_TAKEOFF, EVENT_TOUCHDOWN, Rollout
from core.biped.solver import BipedResult
from core.interpolation import locate
from core.models.smm.event_costs import event_cost
from core.models.smm.event_map import (ANGLE, EVENT_LOG, FAILED, N_STATS, SURFACES,
                                       TRACE_COLUMNS, next_event, start)

_NO_PERIODIC = np.zeros(5, dtype=np.int64)


@dataclass
class EventRollout(Rollout):
    """A rollout with the gait events it passed, (time, surface) rows (0 FA, 1 SSI, 2 SSA),
    and why it ended: "duration", "fell", "left_grid" (an event state outside the grids),
    "no_event" (no next gait event within the interval limit) or "no_control" (no stored
    control of the cell leads on)."""

    gait_events: np.ndarray = None
    end: str = "duration"

    def summary(self) -> dict:
        surfaces = self.gait_events[:, 1].astype(int)
        return {**super().summary(), "end": self.end, "gait_events": int(len(surfaces)),
                **{f"{name}_events": int((surfaces == q).sum()) for q, name in enumerate(SURFACES)}}


class EventTables:
    """A solved gait-event policy flattened once for rollouts."""

    def __init__(self, problem: GaitEventProblem, value, policy):
        self.problem = problem
        self.value = np.concatenate([np.ravel(v) for v in value]).astype(np.float32)
        flat = np.concatenate([np.reshape(p, (-1, 4)) for p in policy]).astype(np.float64)
        if self.value.size != problem.size or len(flat) != problem.size:
            raise ValueError("the tables do not match the problem's grids")
        scale = np.full(4, problem.stiffness_scale())
        scale[ANGLE] = 1.0
        self.controls = flat * scale  # SI units, as next_event takes them
        self.lowers, self.spacings, self.ns, self.strides = problem.kernel_arrays()
        self.offsets = problem.offsets

    @classmethod
    def from_result(cls, problem: GaitEventProblem, result: BipedResult) -> "EventTables":
        return cls(problem, result.value, result.policy)

    def corner_nodes(self, q: int, e: np.ndarray) -> list[int]:
        """Flat indices of the nodes at the corners of the cell holding ``e`` on surface q."""
        d = DIMS[q]
        pos = np.empty(d)
        locate(e, self.lowers[q, :d], self.spacings[q, :d], self.ns[q, :d], _NO_PERIODIC[:d], 1,
               pos)
        base = np.minimum(np.floor(pos).astype(np.int64), self.ns[q, :d] - 2)
        nodes = []
        for corner in range(1 << d):
            bits = np.array([(corner >> i) & 1 for i in range(d)])
            nodes.append(int(self.offsets[q] + ((base + bits) * self.strides[q, :d]).sum()))
        return nodes


class _Scratch:
    def __init__(self, rows: int):
        self.work, self.pp = np.empty((7, 4)), np.empty(4)
        self.cur, self.c = np.empty(4), np.empty(5)
        self.stats, self.log = np.empty(N_STATS), np.empty((EVENT_LOG, 3))
        self.arrival, self.pos = np.empty(5), np.empty(5)
        self.frac, self.offs = np.empty(5), np.empty(5, dtype=np.int64)
        self.trace, self.no_trace = np.empty((rows, TRACE_COLUMNS)), np.empty((0, TRACE_COLUMNS))


def _score(tables: EventTables, q: int, e: np.ndarray, u: np.ndarray, k: _Scratch) -> float:
    """cost + discount·V(next event) of control ``u`` from ``e``; inf if it fails."""
    p = tables.problem
    nq, _ = next_event(q, e, u, p.params, p.step, p.max_interval, p.min_leg_length, k.work,
                       k.pp, k.cur, k.c, k.stats, k.no_trace, k.log)
    if nq == FAILED or not arrive(nq, k.cur, k.c, tables.lowers, tables.spacings, tables.ns,
                                  DIMS, k.arrival, k.pos):
        return np.inf
    cost, decay = event_cost(k.stats, k.cur[2], p.params, p.cost)
    return cost + decay * value_at(tables.value, nq, k.pos, tables.ns, tables.strides,
                                    tables.offsets, DIMS, k.frac, k.offs)


def _start_row(q: int, e: np.ndarray, params: np.ndarray, k: _Scratch) -> np.ndarray:
    start(q, e, params, k.cur, k.c)
    row = np.full((1, TRACE_COLUMNS), np.nan)
    row[0, :6] = [0.0, *k.cur, k.c[0]]
    row[0, 6:8] = 0.0
    row[0, 8] = k.c[1]
    return row


def _in_target(s: np.ndarray, t) -> bool:
    return (abs(s[1] - t.z) <= t.tol_z and abs(s[2] - t.x_dot) <= t.tol_x_dot
            and abs(s[3] - t.z_dot) <= t.tol_z_dot)


def rollout(tables: EventTables, surface: int, encoding, duration: float = 3.0) -> EventRollout:
    """Roll out from ``encoding`` of gait-event ``surface`` until an interval between gait
    events ends at or past ``duration`` s (a policy acts once per interval)."""
    p = tables.problem
    e = np.asarray(encoding, dtype=np.float64)
    g = p.grids[surface] if surface in (0, 1, 2) else None
    if g is None or e.shape != (DIMS[surface],):
        raise ValueError(f"the start needs {DIMS[surface] if g else '?'} coordinates of a "
                         f"gait-event surface (0 FA, 1 SSI, 2 SSA)")
    if np.any(e < np.array(g.lower)) or np.any(e > np.array(g.upper)):
        raise ValueError(f"the start {e.round(4).tolist()} lies outside the {SURFACES[surface]} grid")
    k = _Scratch(int(p.max_interval / p.step) + 2 * EVENT_LOG + 2)
    rows, events, gait_events = [], [], [(0.0, surface)]
    t0, x0, q, reached, end = 0.0, 0.0, surface, np.nan, "duration"
    while t0 < duration:
        candidates = [tables.controls[n] for n in tables.corner_nodes(q, e)
                      if not np.all(np.isnan(tables.controls[n]))]
        scores = [_score(tables, q, e, u, k) for u in candidates]
        if not scores or not np.isfinite(min(scores)):
            end = "no_control"
            if not rows:
                rows.append(_start_row(q, e, p.params, k))
            break
        u = candidates[int(np.argmin(scores))]
        nq, n = next_event(q, e, u, p.params, p.step, p.max_interval, p.min_leg_length,
                           k.work, k.pp, k.cur, k.c, k.stats, k.trace, k.log)
        trace = k.trace[:n].copy()
        trace[:, 0] += t0
        trace[:, 1] += x0
        trace[:, 8:10] += x0
        rows.append(trace if not rows else trace[1:])
        for when, kind, foot in k.log[np.isfinite(k.log[:, 0])]:
            events.append((t0 + when, EVENT_TOUCHDOWN if kind == 0 else EVENT_TAKEOFF, x0 + foot))
        t0, x0 = t0 + k.stats[0], x0 + k.cur[0]
        if nq == FAILED or not arrive(nq, k.cur, k.c, tables.lowers, tables.spacings, tables.ns,
                                      DIMS, k.arrival, k.pos):
            end = "fell" if k.cur[1] <= 0 else ("no_event" if nq == FAILED else "left_grid")
            break
        gait_events.append((t0, nq))
        if np.isnan(reached) and _in_target(k.cur, p.target):
            reached = t0
        q, e = nq, k.arrival[:DIMS[nq]].copy()
    table = np.concatenate(rows) if rows else np.empty((0, TRACE_COLUMNS))
    return EventRollout(table[:, 0], table[:, 1:5], table[:, 5].astype(np.int8), table[:, 6:8],
                        table[:, 8:10], np.array(events, dtype=np.float64).reshape(-1, 3),
                        reached, end == "fell", np.array(gait_events, dtype=np.float64), end)


__all__ = ["EventRollout", "EventTables", "rollout"]
