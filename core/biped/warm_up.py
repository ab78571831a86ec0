"""Compiling (or loading from Numba's cache) the spring-mass biped's kernels before a worker
takes jobs: the sweeps of both biped DPs and their rollouts. A job checks for a cancel or a
shutdown only between sweeps and rollouts, so a kernel compiled inside a job would hold a stop
for as long as the compile takes (76 s for the motion library's rollout on a fresh worker)."""

from __future__ import annotations

import numpy as np

from core.biped import BipedProblem, Target, solve, table_3_1_grids
from core.biped.gait_events import GaitEventProblem, solve as solve_events, table_3_2_grids
from core.biped.gait_events.rollout import EventTables, rollout as roll_events
from core.biped.rollout import PolicyTables, rollout
from core.models import smm
from core.models.smm.event_map import FA

# every node of the two-node grids below lies in it, so one sweep has work to do
_ANYWHERE = Target(z=1.0, x_dot=1.5, z_dot=0.0, tol_z=1.0, tol_x_dot=5.0, tol_z_dot=5.0)


def warm_up() -> None:
    params = smm.params()
    grids = table_3_1_grids(flight_z=(0.6, 1.2, 2), alpha_deg=(40.0, 140.0, 2),
                            leg=(0.8, 1.0, 2), step=(0.25, 1.30, 2), x_dot=(0.0, 4.0, 2),
                            z_dot=(-2.0, 2.0, 2))
    problem = BipedProblem(params, grids, _ANYWHERE, max_rounds=1)
    tables = PolicyTables.from_result(problem, solve(problem))
    rollout(tables, smm.SINGLE, np.array([np.pi / 2, 0.9, 1.0, 0.0]), duration=0.02)

    grids = table_3_2_grids(apex_z=(0.97, 1.15, 2), alpha_deg=(76.0, 100.0, 2),
                            leg=(0.94, 1.0, 2), x_dot=(0.0, 3.0, 2), z_dot=(-1.2, 0.6, 2))
    events = GaitEventProblem(params, grids, _ANYWHERE, max_rounds=1)
    roll_events(EventTables.from_result(events, solve_events(events)), FA,
                [1.0, 1.0], duration=0.05)
