"""The cursor of a job list's next page: the last listed job's (created_at, id), so a page
can be reached after that job is deleted (a ``before=<id>`` of a deleted job names nothing)."""

from __future__ import annotations

import base64
import binascii
from datetime import datetime

from storage.models import Job


def of(job: Job) -> str:
    raw = f"{job.created_at.isoformat()}|{job.id}".encode()
    return base64.urlsafe_b64encode(raw).decode().rstrip("=")


def position(cursor: str) -> tuple[datetime, str]:
    """(created_at, id) of a cursor made by ``of``; ValueError for any other text."""
    try:
        raw = base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4)).decode()
        created, job_id = raw.split("|", 1)
        if "\x00" in job_id:           # no job id holds one, and Postgres text cannot
            raise ValueError("NUL in the id")
        return datetime.fromisoformat(created), job_id
    except (binascii.Error, UnicodeDecodeError, ValueError) as exc:
        raise ValueError("not a cursor of this service: pass the `next` of a listed page") from exc
