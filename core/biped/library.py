"""Motion libraries (thesis Ch. 6): many policy rollouts from a grid of gait-event states,
stored as ragged arrays, with a nearest-neighbour lookup of the trajectory to follow.

Start states are gait events of Fig. 3.8: flight apex (FA: flight, ż = 0, height z) and
single-support apex (SSA: leg vertical, ż = 0, height z = l). A trajectory is rows
(time, x, z, ẋ, ż, phase) from ``offsets[i]`` to ``offsets[i + 1]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from core.biped.rollout import PolicyTables, rollout
from core.models.smm.dynamics import FLIGHT, SINGLE

ROW_COLUMNS = ("time", "x", "z", "x_dot", "z_dot", "phase")
START_COLUMNS = ("phase", "z", "x_dot", "z_dot")


def start_states(apex_z: np.ndarray, stance_z: np.ndarray, x_dot: np.ndarray) -> np.ndarray:
    """(n, 4) rows (phase, z, ẋ, ż): every FA height × speed, then every SSA height × speed."""
    fa = [(FLIGHT, z, v, 0.0) for z in apex_z for v in x_dot]
    ssa = [(SINGLE, z, v, 0.0) for z in stance_z for v in x_dot]
    return np.array(fa + ssa, dtype=np.float64).reshape(-1, 4)


def _encoding(start: np.ndarray) -> tuple[int, np.ndarray]:
    phase, z, x_dot, z_dot = start
    if int(phase) == FLIGHT:
        return FLIGHT, np.array([z, x_dot, z_dot])
    return SINGLE, np.array([np.pi / 2, z, x_dot, z_dot])


def roll_out(tables: PolicyTables, starts: np.ndarray, duration: float,
             min_phase_time: float) -> dict[str, np.ndarray]:
    """Rollouts of ``starts`` as ragged arrays: rows, offsets, reached_at, fell."""
    rows, offsets, reached, fell = [], [0], [], []
    for start in starts:
        phase, e = _encoding(start)
        r = rollout(tables, phase, e, duration=duration, min_phase_time=min_phase_time)
        rows.append(np.column_stack([r.time, r.state, r.phase]).astype(np.float32))
        offsets.append(offsets[-1] + len(r.time))
        reached.append(r.reached_at)
        fell.append(r.fell)
    return {"rows": np.concatenate(rows) if rows else np.zeros((0, 6), np.float32),
            "offsets": np.array(offsets, dtype=np.int64),
            "reached_at": np.array(reached, dtype=np.float32),
            "fell": np.array(fell, dtype=np.uint8)}


def merge(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """One ragged library from chunks in order (offsets shifted)."""
    shift = np.cumsum([0] + [len(p["rows"]) for p in parts[:-1]])
    return {"rows": np.concatenate([p["rows"] for p in parts]),
            "offsets": np.concatenate([[0]] + [p["offsets"][1:] + s for p, s in zip(parts, shift)]),
            "reached_at": np.concatenate([p["reached_at"] for p in parts]),
            "fell": np.concatenate([p["fell"] for p in parts])}


@dataclass
class NearestTrajectory:
    index: int
    distance: float
    start: np.ndarray


class LibraryIndex:
    """A k-d tree over the start states (z, ẋ, ż), scaled by ``scale``, one per phase."""

    def __init__(self, starts: np.ndarray, scale=(0.01, 0.1, 0.1)):
        self.starts, self.scale = starts, np.asarray(scale, dtype=np.float64)
        self.trees = {}
        for phase in np.unique(starts[:, 0]).astype(int):
            members = np.flatnonzero(starts[:, 0] == phase)
            self.trees[phase] = (cKDTree(starts[members, 1:] / self.scale), members)
        every = np.arange(len(starts))
        self.trees[None] = (cKDTree(starts[:, 1:] / self.scale), every)

    def nearest(self, state, phase: int | None = None) -> NearestTrajectory:
        """The trajectory whose start is nearest to ``state`` = (z, ẋ, ż), in ``phase`` if given."""
        if phase not in self.trees:
            raise ValueError(f"the library has no trajectories starting in phase {phase}")
        tree, members = self.trees[phase]
        with np.errstate(over="ignore"):
            scaled = np.asarray(state, dtype=np.float64) / self.scale
        if not np.all(np.isfinite(scaled)):
            raise ValueError("state: too large to compare with the library's starts (give "
                             "z, x_dot, z_dot in m and m/s)")
        distance, k = tree.query(scaled)
        if not np.isfinite(distance):    # its squared distance overflows: no start is nearest
            raise ValueError("state: too far from every start of the library to compare (give "
                             "z, x_dot, z_dot in m and m/s)")
        index = int(members[k])
        return NearestTrajectory(index, float(distance), self.starts[index])
