"""Job.events() says why a stream ended: the job finished, was deleted, or the stream broke.

Found by probing (2027-01): the stream of a job cancelled and deleted between two of the
service's polls never ended (keep-alives for ever, the SDK's read has no timeout), and a
stream cut off by a service restart ended ``events()`` as if the job had finished."""

import json

import httpx
import pytest

from strider import Client
from strider.errors import StriderError
from strider.job import Job


def _client(body: str) -> Client:
    client = Client("http://strider.test")
    client._http = httpx.Client(base_url="http://strider.test", transport=httpx.MockTransport(
        lambda request: httpx.Response(200, text=body,
                                       headers={"content-type": "text/event-stream"})))
    return client


def _event(kind: str, data: dict) -> str:
    return f"event: {kind}\ndata: {json.dumps(data)}\n\n"


def test_events_end_with_the_finished_job():
    done = {"id": "j", "status": "succeeded", "progress": {"iteration": 3}}
    job = Job(_client(_event("progress", {"id": "j", "status": "running", "progress": None})
                      + _event("progress", done) + _event("end", done)), "j")
    assert [e["status"] for e in job.events()] == ["running", "succeeded"]
    assert job.data == done


def test_a_job_deleted_while_streamed_raises_a_404_saying_so():
    job = Job(_client(_event("progress", {"id": "j", "status": "queued", "progress": None})
                      + _event("deleted", {"id": "j", "detail": "job j was deleted while its "
                                           "events were streamed (it was queued)"})), "j")
    seen = []
    with pytest.raises(StriderError, match="was deleted") as err:
        for event in job.events():
            seen.append(event["status"])
    assert err.value.status == 404 and seen == ["queued"]


def test_a_stream_cut_off_before_the_end_raises():
    job = Job(_client(_event("progress", {"id": "j", "status": "running", "progress": None})
                      + ": keep-alive\n\n"), "j")
    with pytest.raises(StriderError, match="ended before the job finished"):
        list(job.events())
