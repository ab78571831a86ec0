"""Jobs: submit, read, list, cancel, and the server-sent progress stream."""

from __future__ import annotations

import asyncio
import json
import logging
from typing import Annotated, Literal

from fastapi import APIRouter, Body, Depends, HTTPException, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, StreamingResponse
from sqlalchemy.orm import Session

from api import page_cursor, validation
from api.deps import get_session, get_settings, load_job, no_job
from api.schemas import (Accepted, Deleted, JobKind, JobList, JobOut, JobSpec, JobStatus,
                         JobSummaryList)
from api.views import job_out, job_summary
from storage import artifacts, jobs
from storage.db import session_for
from storage.models import TERMINAL_STATUSES
from storage.queue import send
from storage.settings import Settings

log = logging.getLogger(__name__)
router = APIRouter(prefix="/v1/jobs", tags=["jobs"])

EXAMPLE = {"kind": "dp", "model": {"name": "linear", "params": {"A": [[0, 1], [0, 0]], "B": [[0], [1]]}},
           "grid": {"lower": [-3, -3], "upper": [3, 3], "divisions": [201, 201]},
           "actions": {"lower": [-1], "upper": [1], "divisions": [3]},
           "cost": {"type": "min_time", "target": {"lower": [-0.05, -0.05], "upper": [0.05, 0.05]}},
           "dt": 0.01, "tolerance": 1e-6, "max_iterations": 100000}


@router.post("", status_code=202, response_model=Accepted,
             responses={422: {"description": "invalid spec; nothing was stored"}})
def submit(spec: Annotated[JobSpec, Body(openapi_examples={"linear min-time": {"value": EXAMPLE}})],
           settings: Settings = Depends(get_settings), session: Session = Depends(get_session)):
    try:
        stored = validation.check(spec, settings, session)
    except validation.SpecError as exc:  # a lone surrogate in a quoted name cannot be encoded
        detail = str(exc).encode("utf-8", "backslashreplace").decode("utf-8")
        return JSONResponse({"detail": detail}, status_code=422)
    try:
        job = jobs.create(session, stored["kind"], stored, validation.spec_hash(stored),
                          reads=validation.sources(stored))
    except jobs.SourceGone as exc:
        return JSONResponse({"detail": str(exc)}, status_code=422)
    try:   # a broker that is down only warns: the job of record is in SQL, the resend loop sends it
        send(settings.broker_url, settings.queue, session, job.id)
    except Exception:  # noqa: BLE001 — recording the send failed; the resend loop sends it again
        log.exception("recording the send of job %s failed; it will be re-sent", job.id)
    return Accepted(id=job.id, status="queued")


@router.get("", response_model=JobList | JobSummaryList)
def list_jobs(status: JobStatus | None = None, kind: JobKind | None = None,
              limit: int = Query(100, ge=1, le=1000),
              cursor: str | None = Query(None, description="the `next` of the page before: only "
                                         "jobs listed after that page (works after its last job "
                                         "was deleted)"),
              before: str | None = Query(None, description="a job id: only older jobs (the "
                                         "next page after the list that ended with it)"),
              view: Literal["full", "summary"] = Query("full", description="summary: without "
                                                       "results and artifacts (a poll's list)"),
              session: Session = Depends(get_session)):
    # one job more than the page tells whether a next page exists (a full last page had a
    # `next` that led to an empty one)
    found = jobs.list_jobs(session, status, kind, limit + 1, _position(session, cursor, before),
                           full=view == "full")
    found, more = found[:limit], len(found) > limit
    following = page_cursor.of(found[-1]) if more else None
    if view == "summary":
        return JobSummaryList(jobs=[job_summary(j) for j in found], next=following)
    return JobList(jobs=[job_out(j) for j in found], next=following)


def _position(session: Session, cursor: str | None, before: str | None):
    """Where the page starts: after the cursor's job or the ``before`` job, or at the top."""
    if cursor is not None and before is not None:
        raise HTTPException(422, "give cursor or before, not both")
    if cursor is not None:
        try:
            return page_cursor.position(cursor)
        except ValueError as exc:
            raise HTTPException(422, f"cursor: {exc}") from None
    if before is None:
        return None
    after = jobs.get(session, before)
    if after is None:
        raise HTTPException(422, f"before: {no_job(before).detail}; a page's `next` cursor "
                                 "survives the deletion of its last job")
    return after.created_at, after.id


@router.get("/{job_id}", response_model=JobOut)
def get_job(job_id: str, session: Session = Depends(get_session)):
    return job_out(load_job(session, job_id))


@router.delete("/{job_id}", response_model=Deleted,
               responses={409: {"description": "the job is not finished, or a job waiting or "
                                               "running reads it"}})
def delete_job(job_id: str, session: Session = Depends(get_session),
               settings: Settings = Depends(get_settings)):
    """Remove a finished job: its record, its artifacts' records and their files."""
    job = load_job(session, job_id)
    if job.status not in TERMINAL_STATUSES:
        if job.cancel_requested:
            raise HTTPException(409, f"job {job_id} is {job.status} and stops at its next check "
                                     "(its cancel was asked): delete it once it has")
        raise HTTPException(409, f"job {job_id} is {job.status}: cancel it first, then delete it")
    _refuse_if_read(session, job_id)
    freed = artifacts.tree_bytes(settings.artifact_dir, job_id)
    if not jobs.delete(session, job_id):    # a reader was submitted meanwhile, it was
        load_job(session, job_id)           # resubmitted, or another delete took it (a 404)
        _refuse_if_read(session, job_id)
        raise HTTPException(409, f"job {job_id} is no longer finished")
    artifacts.remove_tree(settings.artifact_dir, job_id)
    return Deleted(id=job_id, bytes_freed=freed)


def _refuse_if_read(session: Session, job_id: str) -> None:
    readers = jobs.readers(session, job_id)
    if readers:
        named = ", ".join(f"{i} ({status})" for i, status in readers[:5])
        raise HTTPException(409, f"job {job_id} is read by {len(readers)} job(s) not finished: "
                                 f"{named}; delete it once they are")


@router.post("/{job_id}/cancel", response_model=JobOut)
def cancel(job_id: str, session: Session = Depends(get_session)):
    load_job(session, job_id)
    jobs.request_cancel(session, job_id)
    session.expire_all()
    return job_out(load_job(session, job_id))


@router.get("/{job_id}/events", response_class=StreamingResponse,
            responses={200: {"content": {"text/event-stream": {}}}})
async def events(job_id: str, request: Request, settings: Settings = Depends(get_settings)):
    """``event: progress`` with the job JSON whenever status or progress changes,
    then ``event: end`` once the job is terminal (``event: deleted`` with ``{id, detail}``
    where the job was deleted before the stream saw it finish)."""
    def snapshot():
        with session_for(settings.database_url) as session:
            job = jobs.get(session, job_id)
            return None if job is None else job_out(job).model_dump(mode="json")

    first = await run_in_threadpool(snapshot)
    if first is None:
        raise no_job(job_id)

    async def stream():
        data, last, idle = first, None, 0.0
        while True:
            key = (data["status"], json.dumps(data["progress"], sort_keys=True))
            if key != last:
                yield f"event: progress\ndata: {json.dumps(data)}\n\n"
                last, idle = key, 0.0
            if data["status"] in TERMINAL_STATUSES:
                yield f"event: end\ndata: {json.dumps(data)}\n\n"
                return
            if idle >= 15:
                yield ": keep-alive\n\n"
                idle = 0.0
            if await request.is_disconnected():
                return
            await asyncio.sleep(0.5)
            idle += 0.5
            now = await run_in_threadpool(snapshot)
            if now is None:   # cancelled and deleted between two polls: it never ends otherwise
                gone = {"id": job_id, "detail": f"job {job_id} was deleted while its events "
                                                f"were streamed (it was {data['status']})"}
                yield f"event: deleted\ndata: {json.dumps(gone)}\n\n"
                return
            data = now

    return StreamingResponse(stream(), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
