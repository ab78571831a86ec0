"""ORM records to response shapes."""

from __future__ import annotations

from api.schemas import ArtifactInfo, JobOut, JobSummary
from storage.artifacts import grid_axes
from storage.jobs import as_utc
from storage.models import Job


def summary_fields(job: Job) -> dict:
    return dict(
        id=job.id, kind=job.kind, status=job.status, spec=job.spec, spec_hash=job.spec_hash,
        progress=job.progress, error=job.error, cancel_requested=bool(job.cancel_requested),
        created_at=as_utc(job.created_at), started_at=as_utc(job.started_at),
        finished_at=as_utc(job.finished_at), heartbeat_at=as_utc(job.heartbeat_at),
        worker=job.worker, code_version=job.code_version, attempts=job.attempts or 0,
        retries=job.retries or 0)


def job_summary(job: Job) -> JobSummary:
    return JobSummary(**summary_fields(job))


def job_out(job: Job) -> JobOut:
    base = f"/v1/jobs/{job.id}/artifacts"
    return JobOut(
        **summary_fields(job), result=job.result,
        artifacts=[ArtifactInfo(name=a.name, shape=a.shape, dtype=a.dtype, nbytes=a.nbytes,
                                axes=a.axes, attrs=a.attrs or {}, url=f"{base}/{a.name}?format=npy",
                                slice_url=(f"{base}/{a.name}/slice"
                                           if len(grid_axes(a.axes)) >= 2 else None))
                   for a in job.artifacts])
