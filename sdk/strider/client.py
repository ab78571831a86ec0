"""The HTTP client: one ``httpx.Client`` per ``Client``, errors turned into ``StriderError``."""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
from typing import Iterator

import httpx

from strider.errors import StriderError, detail_message, short_text
from strider.job import Job, segment

DEFAULT_URL = "http://127.0.0.1:8000"


class Client:
    """A connection to a Strider service.

    Args:
        url: base address; defaults to ``$STRIDER_URL`` or ``http://127.0.0.1:8000``.
        token: bearer token; defaults to ``$STRIDER_API_TOKEN`` (none when unset).
        timeout: seconds per HTTP request.
    """

    def __init__(self, url: str | None = None, token: str | None = None, timeout: float = 30.0):
        self.url = (url or os.environ.get("STRIDER_URL") or DEFAULT_URL).rstrip("/")
        token = token if token is not None else os.environ.get("STRIDER_API_TOKEN")
        if token and not (token.isascii() and token.isprintable()):
            raise StriderError("the API token must be printable ASCII text (an HTTP header "
                               "carries it)")
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        try:
            self._http = httpx.Client(base_url=self.url, headers=headers, timeout=timeout)
        except httpx.InvalidURL as exc:
            raise StriderError(f"the service address {self.url!r} is not a URL: {exc}") from None

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def request(self, method: str, path: str, **kwargs) -> httpx.Response:
        """Send one request; raise ``StriderError`` with the server's message on 4xx/5xx.

        A GET whose kept-alive connection the server had closed (it does after a 500, or
        when idle) is sent once more on a new one."""
        for attempt in range(2):
            try:
                response = self._http.request(method, path, **kwargs)
                break
            except STALE_CONNECTION as exc:
                if attempt or method.upper() != "GET":
                    raise StriderError(f"cannot reach {self.url}: {exc}") from exc
            except httpx.HTTPError as exc:
                raise StriderError(f"cannot reach {self.url}: {exc}") from exc
            except httpx.InvalidURL as exc:
                raise StriderError(f"not a URL: {self.url}{path}: {exc}") from None
        _raise_for(response)
        return response

    def request_json(self, method: str, path: str, **kwargs):
        """``request``, and its body read as JSON: a StriderError where it is not JSON (the
        address is some other web service)."""
        response = self.request(method, path, **kwargs)
        try:
            return response.json()
        except ValueError:
            raise StriderError(f"{self.url}{path} answered {response.status_code} with "
                               f"something that is not JSON ({short_text(response.text)!r}): "
                               f"is this a Strider service?", response.status_code) from None

    @contextmanager
    def stream(self, method: str, path: str, **kwargs) -> Iterator[httpx.Response]:
        """A streamed response (no read timeout), with the same error handling as ``request``."""
        try:
            with self._http.stream(method, path, timeout=httpx.Timeout(30.0, read=None),
                                   **kwargs) as response:
                if response.status_code >= 400:
                    response.read()
                    _raise_for(response)
                yield response
        except httpx.HTTPError as exc:
            raise StriderError(f"cannot reach {self.url}: {exc}") from exc

    def get_json(self, path: str, **params):
        params = {k: v for k, v in params.items() if v is not None}
        return self.request_json("GET", path, params=params)

    def health(self) -> dict:
        return self.get_json("/v1/health")

    def workers(self) -> list[dict]:
        """The live worker processes: name, host, pid, queue, state (starting, ready), their
        last beat and the job each runs (``job_id``, or None)."""
        return self.get_json("/v1/workers")["workers"]

    def models(self) -> list[dict]:
        """The models the service can solve, with dimensions, parameters and defaults."""
        body = self.get_json("/v1/models")
        return body["models"] if isinstance(body, dict) and "models" in body else body

    def ddp_models(self) -> list[dict]:
        """The ``ddp`` job's models: states (with units), controls, disturbances, parameters."""
        return self.get_json("/v1/models").get("ddp_models", [])   # none before they were listed

    def mjcf(self, name: str, params: dict | None = None, **options) -> str:
        """Model ``name`` (``five_link``, ``swing_leg``, ``rabbit``) as MJCF text, with
        ``params`` over its defaults; RABBIT takes ``floating`` and ``damping``."""
        query = {k: str(v).lower() for k, v in options.items()}
        if params is not None:
            query["params"] = json.dumps(params)
        return self.request("GET", f"/v1/models/{segment(name)}/mjcf", params=query).text

    def experiments(self) -> list[dict]:
        """The named recipes (``GET /v1/experiments``) with their parameters and defaults."""
        return self.get_json("/v1/experiments")["experiments"]

    def run_experiment(self, name: str, **params) -> Job:
        """Queue the experiment ``name`` with ``params`` (the rest take their defaults)."""
        return self.submit({"kind": "experiment", "name": name, "params": params})

    def submit(self, spec: dict) -> Job:
        """Queue a job; the returned ``Job`` is not waited for."""
        try:
            json.dumps(spec, allow_nan=False)
        except ValueError:
            raise StriderError("the spec holds NaN or Infinity, which JSON cannot carry") from None
        except TypeError as exc:
            raise StriderError(f"the spec is not JSON data: {exc}") from None
        body = self.request_json("POST", "/v1/jobs", json=spec)
        return Job(self, body["id"], body)

    def jobs(self, status: str | None = None, kind: str | None = None,
             limit: int | None = None, before: str | None = None,
             view: str | None = None, cursor: str | None = None) -> "JobPage":
        """One page of jobs in the service's order (newest first), optionally filtered;
        ``cursor``: the ``next`` of the page before, for the page after it (``before``: a job
        id, the same for the jobs older than it, while it exists); ``view="summary"``:
        without results and artifacts (``Job.refresh()`` reads them)."""
        body = self.get_json("/v1/jobs", status=status, kind=kind, limit=limit, before=before,
                             view=view, cursor=cursor)
        items = body["jobs"] if isinstance(body, dict) and "jobs" in body else body
        following = body.get("next") if isinstance(body, dict) else None
        return JobPage([Job(self, item["id"], item) for item in items], following)

    def all_jobs(self, status: str | None = None, kind: str | None = None,
                 view: str | None = None, page_size: int = 100) -> Iterator[Job]:
        """Every job, newest first, read a page at a time by the pages' cursors."""
        cursor = None
        while True:
            page = self.jobs(status=status, kind=kind, limit=page_size, view=view, cursor=cursor)
            yield from page
            if page.next is None:
                return
            cursor = page.next

    def job(self, job_id: str) -> Job:
        return Job(self, job_id).refresh()


class JobPage(list):
    """A list of jobs with ``next``, the cursor of the page after it (None: no more)."""

    def __init__(self, jobs: list[Job], next: str | None = None):
        super().__init__(jobs)
        self.next = next


# what a request sent on a connection the server has just closed raises
STALE_CONNECTION = (httpx.RemoteProtocolError, httpx.ReadError, httpx.WriteError)


def _raise_for(response: httpx.Response) -> None:
    if response.status_code < 400:
        return
    try:
        body = response.json()
    except ValueError:
        body = response.text
    raise StriderError(detail_message(response.status_code, body), response.status_code,
                       body if isinstance(body, (dict, list)) else None)
