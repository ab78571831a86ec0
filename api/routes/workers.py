"""GET /v1/workers: the live worker processes on this deployment's queue, and what each runs."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException
from fastapi.concurrency import run_in_threadpool

from api.deps import get_settings
from api.schemas import WorkerList
from storage import worker_registry
from storage.db import session_for
from storage.settings import Settings

router = APIRouter(tags=["workers"])


class RegistryUnreadable(Exception):
    """The registry could not be read (the database is down, or not migrated to it)."""


def live_workers(settings: Settings) -> list[dict]:
    try:
        with session_for(settings.database_url) as session:
            return worker_registry.live(session, worker_registry.stale_after(
                settings.heartbeat_stale_s), settings.queue)
    except Exception as exc:  # noqa: BLE001 — said in one line, without the SQL
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise RegistryUnreadable(f"the worker registry cannot be read ({type(exc).__name__}: "
                                 f"{first[:200]}); is the database up and migrated?") from exc


@router.get("/v1/workers", response_model=WorkerList,
            responses={503: {"description": "the registry cannot be read"}})
async def list_workers(settings: Settings = Depends(get_settings)):
    try:
        return {"workers": await run_in_threadpool(live_workers, settings)}
    except RegistryUnreadable as exc:
        raise HTTPException(503, str(exc)) from None
