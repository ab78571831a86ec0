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
