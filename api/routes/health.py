"""GET /v1/health: is the database reachable, is the broker reachable, how many workers
are alive. Never needs a token.

No live worker is no failure of the service (it stores jobs and serves results), so the
status stays ok; ``warning`` says that queued jobs will wait."""

from __future__ import annotations

from fastapi import APIRouter, Depends
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse
from sqlalchemy import text

from api.deps import get_settings
from api.routes.workers import RegistryUnreadable, live_workers
from storage.db import get_engine
from storage.migrate import current_revision, head_revision
from storage.queue import ping
from storage.settings import Settings

router = APIRouter(tags=["health"])


class NotMigrated(Exception):
    """The database answers but holds another schema than this code's."""


def _check_db(url: str) -> None:
    with get_engine(url).connect() as conn:
        conn.execute(text("SELECT 1"))
        at = current_revision(conn)
    if at != head_revision():
        raise NotMigrated(f"the schema is at revision {at or 'none (no tables)'}, this service "
                          f"needs {head_revision()} (strider serve migrates at start; or "
                          f"alembic upgrade head)")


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
    body = {"status": "ok" if ok else "degraded", **checks}
    if checks["database"] == "ok":
        body.update(await _workers(settings))
    return JSONResponse(body, status_code=200 if ok else 503)


async def _workers(settings: Settings) -> dict:
    try:
        found = await run_in_threadpool(live_workers, settings)
    except RegistryUnreadable as exc:
        return {"workers": None, "warning": str(exc)}
    counts = {state: sum(w["state"] == state for w in found) for state in ("ready", "starting")}
    counts["busy"] = sum(w["state"] == "ready" and w["job_id"] is not None for w in found)
    body: dict = {"workers": counts}
    if not counts["ready"]:
        body["warning"] = (f"no worker is ready on queue '{settings.queue}': queued jobs wait "
                           "until one is " + ("done starting" if counts["starting"] else
                                              "started (strider worker, or python -m workers, "
                                              "with the same STRIDER_QUEUE and database)"))
    return body
