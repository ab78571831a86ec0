"""What every route depends on: the settings, a database session, the bearer-token check."""

from __future__ import annotations

import secrets
from collections.abc import Iterator

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from core.models.base import short
from storage import jobs
from storage.db import session_for
from storage.models import Job
from storage.settings import Settings

bearer = HTTPBearer(auto_error=False, description="required when STRIDER_API_TOKEN is set")


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_session(settings: Settings = Depends(get_settings)) -> Iterator[Session]:
    with session_for(settings.database_url) as session:
        yield session


def require_token(settings: Settings = Depends(get_settings),
                  credentials: HTTPAuthorizationCredentials | None = Depends(bearer)) -> None:
    if settings.api_token is None:
        return
    given = credentials.credentials if credentials and credentials.scheme.lower() == "bearer" else ""
    if not secrets.compare_digest(given.encode(), settings.api_token.encode()):
        raise HTTPException(401, "missing or wrong bearer token (Authorization: Bearer <token>)",
                            headers={"WWW-Authenticate": "Bearer"})


def no_job(job_id: str) -> HTTPException:
    """The 404 of a job id that names no job (a 10 000-character id is not echoed whole)."""
    return HTTPException(404, f"no job {short(job_id, 100)}")


def load_job(session: Session, job_id: str) -> Job:
    job = jobs.get(session, job_id)
    if job is None:
        raise no_job(job_id)
    return job
