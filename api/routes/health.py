"""GET /v1/health: is the database reachable, is the broker reachable. Never needs a token."""

from __future__ import annotations

from fastapi import APIRouter, Depends
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse
from sqlalchemy import text

from api.deps import get_settings
from storage.db import get_engine
from storage.queue import ping
from storage.settings import Settings

router = APIRouter(tags=["health"])


def _check_db(url: str) -> None:
    with get_engine(url).connect() as conn:
        conn.execute(text("SELECT 1"))


@router.get("/v1/health")
async def health(settings: Settings = Depends(get_settings)):
    checks = {}
    for name, check in (("database", lambda: _check_db(settings.database_url)),
                        ("broker", lambda: ping(settings.broker_url, settings.queue))):
        try:
            await run_in_threadpool(check)
            checks[name] = "ok"
        except Exception as exc:  # noqa: BLE001 — reported, not raised
            checks[name] = f"error: {type(exc).__name__}: {exc}"
    ok = all(v == "ok" for v in checks.values())
    return JSONResponse({"status": "ok" if ok else "degraded", **checks}, status_code=200 if ok else 503)
