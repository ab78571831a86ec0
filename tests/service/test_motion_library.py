"""A motion library job: chunks shared by two workers, ragged arrays, nearest-neighbour queries."""

import io
import time

import numpy as np
import pytest

from tests.conftest import LINEAR_MIN_TIME, start_service, wait_status
from tests.service.test_experiment import BIPED_COARSE


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory):
    service = start_service(tmp_path_factory.mktemp("strider-library"), workers=2)
    yield service
    service.stop()


def _array(http, job_id, name):
    return np.load(io.BytesIO(http.get(f"/v1/jobs/{job_id}/artifacts/{name}").content))


def test_library_chunks_run_on_both_workers_and_the_nearest_trajectory_is_returned(two_workers):
    with two_workers.client() as http:
        policy = http.post("/v1/jobs", json={"kind": "experiment", "name": "martin2019_biped_policy",
                                             "params": {**BIPED_COARSE, "rollout_duration": 0.2}})
        source = wait_status(http, policy.json()["id"], {"succeeded", "failed"}, timeout=600)
        assert source["status"] == "succeeded", source["error"]
        params = {"job": source["id"], "gait": "policy", "apex_z_divisions": 4,
                  "stance_z_divisions": 4, "x_dot_divisions": 25, "chunk_size": 5,
                  "duration": 6.0}
        response = http.post("/v1/jobs", json={"kind": "experiment",
                                               "name": "martin2019_motion_library", "params": params})
        assert response.status_code == 202, response.text
        job = wait_status(http, response.json()["id"], {"succeeded", "failed"}, timeout=600)
        assert job["status"] == "succeeded", job["error"]
        # 6 s per trajectory (113 k rows, twice 3 s's): enough work that the second worker is
        # ready, its kernels loaded, before the first has run every chunk alone (with 3 s a
        # busy CI machine once saw one worker take all 40)
        assert job["result"]["trajectories"] == 200 and job["result"]["chunks"] == 40
        assert job["result"]["chunk_workers"] == 2, job["result"]
        starts = _array(http, job["id"], "library_starts")
        offsets = _array(http, job["id"], "library_offsets")
        rows = _array(http, job["id"], "library_rows")
        assert offsets[-1] == len(rows) == job["result"]["rows"]
        assert not (two_workers.data_dir / "artifacts" / job["id"] / "chunks").exists()

        k = 157
        z, x_dot, z_dot = starts[k, 1:]
        hit = http.get(f"/v1/jobs/{job['id']}/library/nearest",
                       params={"state": f"{z + 0.002},{x_dot - 0.01},{z_dot}", "phase": "single"})
        assert hit.status_code == 200, hit.text
        body = hit.json()
        assert body["index"] == k and body["start"]["phase"] == starts[k, 0]
        assert np.allclose(body["rows"], rows[offsets[k]:offsets[k + 1]], atol=1e-6, equal_nan=True)
        # the service's own timing of the k-d tree query; the least of five, since one
        # request on a busy machine may be preempted mid-query
        lookups = [body["lookup_us"]] + [http.get(f"/v1/jobs/{job['id']}/library/nearest", params={
            "state": f"{z},{x_dot},{z_dot}", "phase": "single", "rows": "false"}).json()["lookup_us"]
            for _ in range(4)]
        assert min(lookups) < 1000

        from strider import Client
        with Client(two_workers.url, token="") as client:
            again = client.job(job["id"]).nearest((z, x_dot, z_dot), phase="single", rows=False)
        assert again["index"] == k and "rows" not in again

        for query, status in (({"state": "1,2"}, 422), ({"state": "1,2,x"}, 422),
                              ({"state": "1_0,1,0"}, 422), ({"state": "\u0661,1,0"}, 422),
                              ({"state": "1,2,3", "phase": "double"}, 422)):
            assert http.get(f"/v1/jobs/{job['id']}/library/nearest", params=query).status_code == status
        huge = http.get(f"/v1/jobs/{job['id']}/library/nearest", params={"state": "1e308,1,1"})
        assert huge.status_code == 422 and "too large" in huge.text, huge.text   # not scipy's words
        assert http.get(f"/v1/jobs/{source['id']}/library/nearest",
                        params={"state": "1,2,3"}).status_code == 404

        # a cancelled library leaves no chunks behind (found by probing, 2026-12-25: they
        # stayed until the job was deleted)
        cancelled = http.post("/v1/jobs", json={"kind": "experiment",
                                                "name": "martin2019_motion_library",
                                                "params": params}).json()["id"]
        deadline = time.monotonic() + 300
        while ((http.get(f"/v1/jobs/{cancelled}").json().get("progress") or {}).get("iteration") or 0) < 2:
            assert time.monotonic() < deadline, "no chunk of the second library finished"
            time.sleep(0.2)
        http.post(f"/v1/jobs/{cancelled}/cancel")
        assert wait_status(http, cancelled, {"cancelled", "succeeded"}, timeout=120)["status"] == "cancelled"
        folder = two_workers.data_dir / "artifacts" / cancelled / "chunks"
        while folder.exists():          # a chunk another worker ran may land just after
            assert time.monotonic() < deadline + 30, sorted(p.name for p in folder.iterdir())
            time.sleep(0.2)


def test_a_chunk_claimed_by_a_worker_that_died_is_taken_over(tmp_path):
    """Found by probing (2026-12-25): a chunk worker killed mid-chunk left its claim, which
    counted as live for 10 minutes while the job waited on it. A claim is now abandoned once
    its claimant has left the worker registry."""
    import os
    import time

    from workers import chunks

    claim = tmp_path / "0.claim"
    claim.write_text("worker-2@41")
    assert not chunks._claim(claim, "worker-1@40", {"worker-1@40", "worker-2@41"}, 0.0)
    assert not chunks._claim(claim, "worker-1@40", {"worker-1@40"}, grace_s=60.0)  # a moment old
    assert not chunks._claim(claim, "worker-1@40", None)        # no registry: trust young claims
    assert chunks._claim(claim, "worker-1@40", {"worker-1@40"}, 0.0)
    assert claim.read_text().split("\n")[0] == "worker-1@40"
    old = time.time() - chunks.STALE_S - 1
    os.utime(claim, (old, old))
    assert chunks._claim(claim, "worker-3@42", None)             # the registry unread: by age
    assert claim.read_text().split("\n")[0] == "worker-3@42"


def test_a_chunk_claimed_by_a_dead_child_of_a_live_worker_is_taken_over(tmp_path):
    """Found by probing (2026-12-25): the children of a Celery-CLI prefork worker share one
    name in the registry, so a child killed mid-chunk left a claim that counted as live for
    10 minutes. (Such pools are refused now; a process killed on this host still stays in the
    registry for its stale limit.) A claim also names its host and process; a process gone
    frees it."""
    import multiprocessing
    import os
    import socket

    from workers import chunks

    claim = tmp_path / "0.claim"
    child = multiprocessing.get_context("fork").Process(
        target=chunks._claim, args=(claim, "celery@host"))
    child.start()
    child.join()
    assert claim.read_text() == f"celery@host\n{socket.gethostname()} {child.pid}"
    live = {"celery@host"}
    assert chunks._claim(claim, "celery@host", live, grace_s=60.0)   # its process is gone
    assert claim.read_text().endswith(f" {os.getpid()}")
    assert not chunks._claim(claim, "celery@host", live, grace_s=60.0)   # this one lives
    claim.write_text(f"celery@host\nanother-host {child.pid}")      # another host: by registry
    assert not chunks._claim(claim, "celery@host", live, grace_s=0.0)


def test_nearest_refuses_a_repeated_parameter_rather_than_keeping_its_last(sqlite_service):
    """Found by probing (2027-01): state=1,2,3&state=4,5,6 answered for 4,5,6 with a 200, as
    if the first had not been given (the slice endpoint refuses a repeated parameter)."""
    with sqlite_service.client() as http:
        job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        wait_status(http, job_id, {"succeeded", "failed"})
        path = f"/v1/jobs/{job_id}/library/nearest"
        for query in ("state=1,2,3&state=4,5,6", "state=1,2,3&phase=flight&phase=single",
                      "state=1,2,3&rows=true&rows=false"):
            twice = http.get(f"{path}?{query}")
            assert twice.status_code == 422 and "given more than once" in twice.text, twice.text
        assert http.get(f"{path}?state=1,2,3").status_code == 404       # no library: as before
