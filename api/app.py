"""The FastAPI application: routers, bearer-token guard, the dashboard, the re-enqueue loop."""

from __future__ import annotations

import asyncio
import contextlib
import logging
from pathlib import Path

from fastapi import Depends, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.exc import DBAPIError, InterfaceError, OperationalError, ProgrammingError

from api import requeue
from api.deps import require_token
from api.head import HeadAsGet
from api.routes import artifacts, health, jobs, library, models, workers
from storage.artifacts import ArtifactMissing
from storage.settings import Settings, get_settings

FRONTEND_DIR = Path(__file__).resolve().parent.parent / "frontend"
log = logging.getLogger(__name__)
MAX_ERRORS = 20      # a 422 lists at most this many bad fields (a body may hold 10⁵ unknown keys)


def _cut(part, limit: int = 100):
    return part[:limit] + "…" if isinstance(part, str) and len(part) > limit else part


async def validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    """422 listing each bad field. The offending input is left out: it may be NaN or inf,
    which JSON cannot carry back. A key in the path (an unknown field's name) and a message
    quoting the input are cut short, and at most MAX_ERRORS fields are listed. A body sent
    as something other than JSON gets a 415 that says so (FastAPI reads it as no object)."""
    kind = request.headers.get("content-type", "")
    if request.method == "POST" and "json" not in kind.lower():
        return JSONResponse({"detail": f"the body must be JSON, sent with Content-Type: "
                                       f"application/json (got {_cut(kind or 'none', 60)!r})"},
                            status_code=415)
    found = exc.errors()
    errors = [{"loc": [_cut(part) for part in e.get("loc", ())], "msg": _cut(e.get("msg", ""), 300),
               "type": e.get("type", "")} for e in found[:MAX_ERRORS]]
    if len(found) > MAX_ERRORS:
        errors.append({"loc": [], "msg": f"and {len(found) - MAX_ERRORS:,} more errors",
                       "type": "more_errors"})
    return JSONResponse({"detail": errors}, status_code=422)


async def artifact_missing(_request: Request, exc: ArtifactMissing) -> JSONResponse:
    return JSONResponse({"detail": str(exc)}, status_code=410)


async def database_unavailable(_request: Request, exc: DBAPIError) -> JSONResponse:
    """A database that is down, or has no tables yet, is the service's state, not a fault in
    the request: 503 with the reason, where FastAPI would answer a bare 500."""
    text = str(exc.orig if exc.orig is not None else exc).strip()
    first = text.splitlines()[0][:200] if text else type(exc).__name__
    low = first.lower()       # SQLite's and PostgreSQL's words for a table not there
    missing = "no such table" in low or ("relation" in low and "does not exist" in low)
    if isinstance(exc, ProgrammingError) and not missing:       # a fault of ours, not its state
        log.error("database error: %s", text)
        return JSONResponse({"detail": "internal error (a database statement failed)"}, status_code=500)
    reason = ("the job database is not migrated (strider serve migrates it at start; or "
              "alembic upgrade head)" if missing else "the job database cannot be reached")
    log.warning("%s: %s", reason, first)
    return JSONResponse({"detail": f"{reason}: {first}"}, status_code=503)


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    settings.ensure_dirs()

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI):
        # load the models' and recipes' kernels now, not on the first submit
        import core.dp.spec  # noqa: F401
        import core.experiments  # noqa: F401
        task = asyncio.create_task(requeue.loop(settings))
        try:
            yield
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    app = FastAPI(title="Strider", version="1", lifespan=lifespan,
                  description="Control policies for legged robots: submit solve jobs, watch them, "
                              "download value functions, policies and slices.")
    app.state.settings = settings
    app.add_middleware(HeadAsGet)
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(ArtifactMissing, artifact_missing)
    for unavailable in (OperationalError, InterfaceError, ProgrammingError):
        app.add_exception_handler(unavailable, database_unavailable)
    app.include_router(health.router)
    guarded = [Depends(require_token)]
    for router in (models.router, jobs.router, artifacts.router, library.router, workers.router):
        app.include_router(router, dependencies=guarded)
    if FRONTEND_DIR.is_dir():
        app.mount("/", StaticFiles(directory=FRONTEND_DIR, html=True), name="dashboard")
    else:
        log.warning("no dashboard folder at %s", FRONTEND_DIR)
    return app
