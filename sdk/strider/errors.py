"""Exceptions raised by the client."""

from __future__ import annotations


class StriderError(Exception):
    """The service refused a request or could not be reached.

    Attributes:
        status: HTTP status code, or None when no response came back.
        message: the server's explanation (its ``detail``), readable as is.
        body: the error response's JSON body (``GET /v1/health``'s 503 says there which
            check failed), or None.
    """

    def __init__(self, message: str, status: int | None = None, body=None):
        super().__init__(f"{status}: {message}" if status else message)
        self.status = status
        self.message = message
        self.body = body


class JobFailed(StriderError):
    """A waited-for job ended ``failed`` or ``cancelled``; ``job`` holds its last state."""

    def __init__(self, job, message: str):
        super().__init__(message)
        self.job = job


class WaitTimeout(StriderError, TimeoutError):
    """``Job.wait`` ran out of time before the job finished."""


def short_text(text: str, limit: int = 200) -> str:
    return text if len(text) <= limit else text[:limit] + "…"


def detail_message(status: int, body) -> str:
    """Turn a FastAPI error body (``detail`` as text or a list of pydantic errors) into text;
    another JSON object (the health check's) as its text entries, "key: value; …"."""
    if isinstance(body, dict) and "detail" not in body:
        return "; ".join(f"{k}: {v}" for k, v in body.items() if isinstance(v, str)) or f"HTTP {status}"
    detail = body.get("detail", body) if isinstance(body, dict) else body
    if isinstance(detail, list):
        parts = []
        for err in detail:
            if isinstance(err, dict):
                loc = ".".join(str(x) for x in err.get("loc", ()) if x != "body")
                msg = err.get("msg", str(err))
                parts.append(f"{loc}: {msg}" if loc else msg)
            else:
                parts.append(str(err))
        return "; ".join(parts)
    if detail in (None, ""):
        return f"HTTP {status}"
    return detail if isinstance(detail, str) else str(detail)
