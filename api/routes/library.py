"""Nearest-neighbour lookups in a motion library job (thesis Ch. 6)."""

from __future__ import annotations

import math
import time
from functools import lru_cache
from pathlib import Path

import numpy as np
from fastapi import APIRouter, Depends, HTTPException, Query, Request
from sqlalchemy.orm import Session

from api.deps import get_session, get_settings, load_job
from api.routes.artifacts import NUMBER, given_once, why_none
from core.models.base import short
from storage import artifacts as store
from storage.settings import Settings

router = APIRouter(prefix="/v1/jobs/{job_id}/library", tags=["library"])
PHASES = {"flight": 0, "single": 1}
PARTS = ("library_starts", "library_offsets", "library_rows")


def _paths(session: Session, job_id: str) -> tuple[str, ...]:
    job = load_job(session, job_id)
    found = {a.name: a.path for a in job.artifacts if a.name in PARTS}
    if len(found) != len(PARTS):
        why = why_none(job.status) or " (run the martin2019_motion_library experiment)"
        raise HTTPException(404, f"job '{job_id}' holds no motion library{why}")
    return tuple(found[p] for p in PARTS)


@lru_cache(maxsize=2)
def _library(root: Path, starts: str, offsets: str, rows: str):
    """The k-d tree, offsets and rows of a library, loaded once per API process (the thesis's
    30,300-trajectory library is ~75 MB of float32 rows)."""
    from core.biped.library import LibraryIndex

    return (LibraryIndex(store.read_array(root, starts)), store.read_array(root, offsets),
            store.read_array(root, rows))


def _state(text: str) -> np.ndarray:
    tokens = [t.strip() for t in text.split(",")]
    if not all(NUMBER.fullmatch(t) for t in tokens):   # float() also takes 1_0 and ١
        raise HTTPException(422, f"state: {short(text, 100)} is not three numbers "
                                 f"z,x_dot,z_dot")
    values = np.array([float(t) for t in tokens])
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise HTTPException(422, "state: give three finite numbers z,x_dot,z_dot")
    return values


@router.get("/nearest")
def nearest(job_id: str, request: Request,
            state: str = Query(..., description="z,x_dot,z_dot of the mass at a gait event"),
            phase: str | None = Query(None, description="flight (apex) or single (support apex)"),
            rows: bool = Query(True, description="include the trajectory's rows"),
            settings: Settings = Depends(get_settings), session: Session = Depends(get_session)):
    """The trajectory whose start is nearest to ``state`` (distance in grid-scaled units)."""
    given_once(request, ("state", "phase", "rows"))   # a repeated one kept its last value
    if phase is not None and phase not in PHASES:
        raise HTTPException(422, f"phase: one of {sorted(PHASES)}")
    starts, offsets, rows_path = _paths(session, job_id)
    query = _state(state)
    index, bounds, table = _library(settings.artifact_dir, starts, offsets, rows_path)
    began = time.perf_counter()
    try:
        hit = index.nearest(query, None if phase is None else PHASES[phase])
    except ValueError as exc:
        raise HTTPException(422, str(exc)) from None
    lookup_us = (time.perf_counter() - began) * 1e6
    out = {"index": hit.index, "distance": hit.distance, "lookup_us": lookup_us,
           "start": dict(zip(("phase", "z", "x_dot", "z_dot"), hit.start.tolist()))}
    if rows:
        lo, hi = int(bounds[hit.index]), int(bounds[hit.index + 1])
        block = table[lo:hi]
        out["columns"] = ["time", "x", "z", "x_dot", "z_dot", "phase"]
        out["rows"] = [[None if not math.isfinite(x) else x for x in r] for r in block.tolist()]
    return out
