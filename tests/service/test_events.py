"""GET /v1/jobs/{id}/events streams progress as server-sent events and ends with `end`."""

import json

from tests.conftest import LINEAR_MIN_TIME, wait_status


def read_events(response):
    event, data = None, []
    for line in response.iter_lines():
        if line.startswith("event:"):
            event = line.split(":", 1)[1].strip()
        elif line.startswith("data:"):
            data.append(line.split(":", 1)[1].strip())
        elif line == "" and event:
            yield event, json.loads("\n".join(data))
            event, data = None, []


def test_events_stream_progress_then_end(sqlite_service):
    spec = {**LINEAR_MIN_TIME, "grid": {**LINEAR_MIN_TIME["grid"], "divisions": [121, 121]},
            "dt": 0.01, "tolerance": 1e-7}
    with sqlite_service.client() as http:
        job_id = http.post("/v1/jobs", json=spec).json()["id"]
        seen = []
        with http.stream("GET", f"/v1/jobs/{job_id}/events", timeout=120) as response:
            assert response.status_code == 200
            assert response.headers["content-type"].startswith("text/event-stream")
            for event, data in read_events(response):
                seen.append((event, data))
                if event == "end":
                    break
    assert seen[0][0] == "progress" and seen[0][1]["id"] == job_id
    assert seen[-1][0] == "end" and seen[-1][1]["status"] == "succeeded"
    statuses = [d["status"] for e, d in seen if e == "progress"]
    assert statuses[-1] == "succeeded"
    iterations = [d["progress"]["iteration"] for e, d in seen if e == "progress" and d["progress"]]
    assert iterations == sorted(iterations) and iterations[-1] == seen[-1][1]["result"]["iterations"]


def test_events_of_unknown_job_is_404(sqlite_service):
    with sqlite_service.client() as http:
        assert http.get("/v1/jobs/nope/events").status_code == 404


def test_head_answers_like_get_without_a_body_and_does_not_hold_a_stream(sqlite_service):
    """Found by probing (2026-12-20): HEAD on any API path was a 404 (it fell through to the
    dashboard's files), so a monitor probing with HEAD was told the service had nothing."""
    import time

    import httpx

    from tests.service.test_cancel_and_failure import LONG_SOLVE

    with sqlite_service.client() as http:
        job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        done = wait_status(http, job_id, {"succeeded", "failed"})
        for path in ("/v1/health", f"/v1/jobs/{job_id}", f"/v1/jobs/{job_id}/artifacts/value"):
            got, head = http.get(path), http.head(path)
            assert head.status_code == got.status_code == 200 and head.content == b""
            assert head.headers["content-length"] == str(len(got.content))
        assert http.head("/v1/jobs/nope").status_code == 404
        assert http.head("/").status_code == 200                          # the dashboard
        running = http.post("/v1/jobs", json=LONG_SOLVE).json()["id"]
        started = time.monotonic()
        head = httpx.head(f"{sqlite_service.url}/v1/jobs/{running}/events", timeout=30)
        assert head.status_code == 200 and head.content == b""
        assert time.monotonic() - started < 10          # the stream ended with the headers
        http.post(f"/v1/jobs/{running}/cancel")
    assert done["status"] == "succeeded"


def test_stream_of_a_job_deleted_between_two_polls_ends_saying_so(tmp_path):
    """Found by probing (2027-01): a queued job cancelled and deleted within one of the
    stream's 0.5 s polls left its stream sending keep-alives for ever (6 of 6 tries), and
    the SDK's events() (no read timeout) hung with it."""
    import threading
    import time

    import httpx
    import pytest

    from strider import Client
    from strider.errors import StriderError
    from tests.conftest import start_service

    service = start_service(tmp_path / "svc", workers=0)      # the job stays queued
    try:
        with service.client() as http:
            job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
            seen, sdk_error = [], []

            def watch_sdk():
                with Client(service.url, token="") as client:
                    try:
                        list(client.job(job_id).events())
                    except StriderError as exc:
                        sdk_error.append(exc)

            sdk = threading.Thread(target=watch_sdk, daemon=True)
            started = time.monotonic()
            with httpx.stream("GET", f"{service.url}/v1/jobs/{job_id}/events",
                              timeout=httpx.Timeout(10, read=20)) as response:
                sdk.start()
                for event, data in read_events(_until(response, started + 25)):
                    seen.append((event, data))
                    if len(seen) == 1:     # the queued job's first event: now remove it
                        time.sleep(0.2)
                        assert http.post(f"/v1/jobs/{job_id}/cancel").status_code == 200
                        assert http.delete(f"/v1/jobs/{job_id}").status_code == 200
            sdk.join(10)
            assert time.monotonic() - started < 20, seen      # it ended, with no keep-alive
            # a poll may land between the cancel and the delete: then the stream ends as usual
            if seen[-1][0] == "end":
                pytest.skip("the stream saw the cancel before the delete")
            assert seen[-1][0] == "deleted" and seen[-1][1]["id"] == job_id
            assert "was deleted" in seen[-1][1]["detail"]
            assert not sdk.is_alive()                 # the SDK's stream ended too
            assert all(exc.status == 404 and "was deleted" in str(exc) for exc in sdk_error)
    finally:
        service.stop()


class _until:
    """A streamed response whose lines stop at ``deadline`` (time.monotonic()); keep-alive
    comments every 15 s would reset any read timeout."""

    def __init__(self, response, deadline):
        self.response, self.deadline = response, deadline

    def iter_lines(self):
        import time

        for line in self.response.iter_lines():
            if time.monotonic() > self.deadline:
                return
            yield line
