"""GET /v1/workers: the live worker processes on this deployment's queue, and what each runs."""

from __future__ import annotations

from fastapi import APIRouter, Depends
from fastapi.concurrency import run_in_threadpool

from api.deps import get_settings
from api.schemas import WorkerList
from storage import worker_registry
from storage.db import session_for
from storage.settings import Settings

router = APIRouter(tags=["workers"])


def live_workers(settings: Settings) -> list[dict]:
    with session_for(settings.database_url) as session:
        return worker_registry.live(session, settings.heartbeat_stale_s, settings.queue)


@router.get("/v1/workers", response_model=WorkerList)
async def list_workers(settings: Settings = Depends(get_settings)):
    return {"workers": await run_in_threadpool(live_workers, settings)}
