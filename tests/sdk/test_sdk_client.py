"""The Python client against a real local service."""

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from strider import Client, Job, JobFailed, StriderError, WaitTimeout
from strider.errors import detail_message
from strider.job import segment
from strider.local import LocalService

REPO = Path(__file__).resolve().parents[2]


def test_submit_wait_reports_a_converged_result(client, make_spec):
    job = client.submit(make_spec())
    assert job.data["status"] == "queued"
    assert job.wait(progress=False, timeout=120) is job
    assert job.status() == "succeeded"
    result = job.result
    assert result["converged"] is True
    assert result["states"] == 41 * 41
    assert 0 < result["iterations"] < 5000
    assert result["residual"] <= 1e-5
    assert job.progress["iteration"] == result["iterations"]


def test_wait_shows_a_progress_bar(client, make_spec, capsys):
    job = client.submit(make_spec()).wait(progress=True, timeout=120)
    err = capsys.readouterr().err
    assert f"job {job.id}" in err
    assert f"{job.result['iterations']}/{job.result['iterations']}" in err  # shown full at the end
    assert "residual=" in err


def test_wait_counts_the_stages_of_a_staged_recipe(client, capsys):
    job = client.submit({"kind": "experiment", "name": "morimoto2003_swing_leg",
                         "params": {"trials": 2}}).wait(progress=True, timeout=300)
    err = capsys.readouterr().err
    assert job.progress["stage"] == "the trials" and job.progress["stages"] == 3
    assert "3/3" in err and "stage=the trials" in err
    # a trajectory's step axis has the sample times as coordinates (the probe of 2026-12-19
    # found a KeyError here)
    np.testing.assert_allclose(job.artifact("nominal_x").coords(0)[:3], [0.0, 0.001, 0.002])


def test_artifact_is_the_value_table_with_its_axes(client, finished_job):
    job = client.job(finished_job["id"])
    value = job.artifact("value")
    assert value.array.shape == (41, 41)
    assert value.array.dtype == np.float32
    assert [a["divisions"] for a in value.axes] == [41, 41]
    assert value.coords(0)[0] == -3 and value.coords(0)[-1] == 3
    # Kruzkov-transformed minimum time: 0 on the target (the origin), at most 1 elsewhere
    assert value.array[20, 20] == 0
    assert np.nanmax(value.array) <= 1 and value.array.max() > 0.5
    basin = job.artifact("basin").array
    assert basin[20, 20] and not basin.all()
    policy = job.artifact("policy")
    assert policy.array.shape == (41, 41, 1) and len(policy.grid_axes) == 2
    with pytest.raises(StriderError, match="axis 2 .* is not a grid axis"):
        policy.coords(2)
    np.testing.assert_array_equal(value.coords(value.axes[1]["name"]), value.coords(1))
    with pytest.raises(StriderError, match=r"has 2 axes .* no axis 9"):
        value.coords(9)
    with pytest.raises(StriderError, match="names no axis"):
        value.coords("nonsense")
    with pytest.raises(TypeError, match="index .* or a name"):
        value.coords(1.0)
    assert set(np.unique(policy.array)) <= {-1.0, 0.0, 1.0}


def test_unknown_artifact_names_the_known_ones(client, finished_job):
    with pytest.raises(StriderError, match="value"):
        client.job(finished_job["id"]).artifact("nonsense")


def test_a_cancelled_jobs_missing_artifact_says_why(client):
    """Found by probing (2026-12-25): the SDK said only "it has []", where the service says
    such a job keeps none."""
    import time

    job = client.submit({"kind": "pi2", "updates": 1500}).cancel()
    deadline = time.monotonic() + 120
    while job.status() != "cancelled":
        assert time.monotonic() < deadline
        time.sleep(0.2)
    with pytest.raises(StriderError, match=r"it was cancelled: such a job keeps none"):
        job.artifact("theta")


def test_slice_matches_the_downloaded_array(client, finished_job):
    job = client.job(finished_job["id"])
    whole = job.artifact("time").array
    cut = job.slice("time", axes=(0, 1))
    values = np.array(cut["values"], dtype=float)  # JSON null (infinite time) -> nan
    assert values.shape == (41, 41)
    np.testing.assert_allclose(values, np.where(np.isfinite(whole), whole, np.nan), rtol=1e-6)
    assert cut["coords"]["x"][0] == -3 and len(cut["coords"]["y"]) == 41
    transposed = np.array(job.slice("time", axes=(1, 0))["values"], dtype=float)
    np.testing.assert_allclose(transposed, values.T, rtol=1e-6)
    # by name too (found by probing, 2026-12-20: names raised ValueError, and floats were
    # cut down to the axis below)
    names = [a["name"] for a in job.artifact("time").axes]
    assert job.slice("time", axes=(names[1], names[0]))["values"] == job.slice("time", axes=(1, 0))["values"]
    with pytest.raises(TypeError, match="index .* or a name"):
        job.slice("time", axes=(0.7, 1.2))


def test_ids_and_names_are_one_path_segment(client, finished_job):
    """Found by probing (2026-12-20): ids went into the URL as they were, so
    client.job("../health") returned the health body as a job."""
    for odd in ("../health", "..", "a?b=1", "a#b", f"{finished_job['id']}/artifacts"):
        with pytest.raises(StriderError) as err:
            client.job(odd)
        assert err.value.status == 404, odd
    job = client.job(finished_job["id"])
    with pytest.raises(StriderError) as err:
        job.client.request("GET", f"{job._path}/artifacts/{segment('../../health')}")
    assert err.value.status == 404


def test_slice_at_fixes_the_other_axis(client, make_spec):
    spec = make_spec(model={"name": "linear", "params": {"A": [[0, 1, 0], [0, 0, 0], [0, 0, -1]],
                                                         "B": [[0], [1], [0]]}},
                     grid={"lower": [-2, -2, -1], "upper": [2, 2, 1], "divisions": [11, 11, 5]},
                     cost={"type": "min_time", "target": {"lower": [-0.5] * 3, "upper": [0.5] * 3}})
    job = client.submit(spec).wait(progress=False, timeout=120)
    whole = job.artifact("value").array
    cut = job.slice("value", axes=(0, 2), at=[0.8])  # axis 1 at 0.8 -> nearest point 0.8 (index 7)
    assert list(cut["at"].values()) == pytest.approx([0.8])
    np.testing.assert_allclose(np.array(cut["values"], dtype=float), whole[:, 7, :], rtol=1e-6)
    assert job.slice("value", axes=(0, 2), at={1: 0.8})["values"] == cut["values"]
    assert job.slice("value", axes=(0, 2), at={"x1": 0.8})["values"] == cut["values"]
    # an empty dict: the free axis takes its midpoint (x2 = 0, index 2)
    mid = job.slice("value", axes=(0, 1), at={})
    np.testing.assert_allclose(np.array(mid["values"], dtype=float), whole[:, :, 2], rtol=1e-6)
    by_name = job.slice("value", axes=(1, 2), at={"x0": -1.2})
    np.testing.assert_allclose(np.array(by_name["values"], dtype=float), whole[2], rtol=1e-6)  # x0 = -1.2
    with pytest.raises(StriderError, match="not sliced"):
        job.slice("value", axes=(0, 2), at={0: 0.5})
    # found by probing (2026-12-25): a string or a word gave Python's bare float() error
    with pytest.raises(StriderError, match="not a string"):
        job.slice("value", axes=(0, 2), at="x1:0.8")
    with pytest.raises(StriderError, match="every coordinate must be a number"):
        job.slice("value", axes=(0, 2), at={"x1": "middle"})
    # within half a cell of an end (x1's points are 0.4 apart) the end point stands for it
    assert job.slice("value", axes=(0, 2), at={"x1": 2.19})["at"] == {"x1": pytest.approx(2.0)}
    assert job.kind == "dp"
    path = f"/v1/jobs/{job.id}/artifacts/value/slice"
    for at, message in (("x2:0.5,x2:-0.5", "fixed once"), (":0.5", "axis:value pairs"),
                        ("1_0", "not a number"), ("\u0663", "not a number"),
                        ("inf", "not a number"), ("1e999", "finite"),
                        ("x2:1.3", r"x2 = 1.3 lies outside its axis \[-1, 1\]"),
                        ("-1.3", "outside its axis")):
        with pytest.raises(StriderError, match=message):
            client.request("GET", path, params={"axes": "0,1", "at": at})
    with pytest.raises(StriderError, match="has no axis besides the grid's"):
        client.request("GET", path, params={"axes": "0,1", "component": 1})


def test_bad_spec_raises_with_the_server_message(client, make_spec):
    before = len(client.jobs())
    with pytest.raises(StriderError) as err:
        client.submit(make_spec(grid={"lower": [3, -3], "upper": [-3, 3], "divisions": [41, 41]}))
    assert err.value.status == 422
    assert "lower" in err.value.message and "upper" in err.value.message
    with pytest.raises(StriderError, match="unknown model"):
        client.submit(make_spec(model={"name": "no-such-model", "params": {}}))
    assert len(client.jobs()) == before  # nothing stored


def test_missing_job_is_a_404(client):
    with pytest.raises(StriderError) as err:
        client.job("no-such-job")
    assert err.value.status == 404


def test_unreachable_service_is_a_clear_error():
    with pytest.raises(StriderError, match="cannot reach"):
        Client("http://127.0.0.1:9", timeout=2).models()


def test_cancel_stops_a_running_job(client, slow_spec):
    job = client.submit(slow_spec)
    deadline = time.monotonic() + 120           # a busy machine's worker may take a while
    while job.status() != "running":
        assert time.monotonic() < deadline, job.data
        time.sleep(0.1)
    with pytest.raises(WaitTimeout):
        job.wait(progress=False, timeout=1.5, poll=0.2)
    job.cancel()
    # with the server's reason
    with pytest.raises(JobFailed, match=r"was cancelled: cancelled (after \d+ sweeps?|while)") as err:
        job.wait(progress=False, timeout=30, poll=0.2)
    assert err.value.job.data["status"] == "cancelled"
    assert job.data["progress"].get("iteration", 0) < slow_spec["max_iterations"]


def test_jobs_filter_by_status_and_kind(client, finished_job):
    succeeded = [j.id for j in client.jobs(status="succeeded")]
    assert finished_job["id"] in succeeded
    assert finished_job["id"] in [j.id for j in client.jobs(kind="dp")]
    assert all(j.data["status"] == "queued" for j in client.jobs(status="queued"))
    assert finished_job["id"] not in [j.id for j in client.jobs(status="failed")]
    assert len(client.jobs(limit=1)) == 1


def test_models_lists_parameters_and_dimensions(client):
    models = {m["name"]: m for m in client.models()}
    assert {"linear", "pendulum"} <= set(models)
    assert models["pendulum"]["state_dim"] == 2 and models["pendulum"]["action_dim"] == 1
    assert "A" in [p["name"] for p in models["linear"]["params"]]


def test_token_from_argument_or_environment(token_service, monkeypatch):
    monkeypatch.delenv("STRIDER_API_TOKEN", raising=False)
    with pytest.raises(StriderError) as err:
        Client(token_service.url).models()
    assert err.value.status == 401
    with pytest.raises(StriderError):
        Client(token_service.url, token="wrong").models()
    assert Client(token_service.url, token=token_service.token).models()
    monkeypatch.setenv("STRIDER_API_TOKEN", token_service.token)
    assert Client(token_service.url).models()


def test_validation_error_lists_become_one_line():
    body = {"detail": [{"loc": ["body", "grid", "lower"], "msg": "Field required"},
                       {"loc": ["body", "dt"], "msg": "must be positive"}]}
    assert detail_message(422, body) == "grid.lower: Field required; dt: must be positive"
    assert detail_message(500, {"detail": ""}) == "HTTP 500"


def test_events_stream_progress_until_the_end(client, make_spec):
    job = client.submit(make_spec(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [101, 101]},
                                  dt=0.001, tolerance=1e-12, max_iterations=1500))
    events = list(job.events())
    assert events and all(e["id"] == job.id for e in events)
    iterations = [(e["progress"] or {}).get("iteration") or 0 for e in events]
    assert iterations == sorted(iterations) and len(set(iterations)) >= 2
    assert job.data["status"] == "succeeded"  # the closing event updates the job
    assert job.data["progress"]["iteration"] == 1500
    with pytest.raises(StriderError) as err:
        list(Job(client, "no-such-job").events())
    assert err.value.status == 404


def test_wait_raises_with_the_error_of_a_failed_job(client, failing_job):
    job = client.job(failing_job)
    with pytest.raises(JobFailed, match="infinite or NaN") as err:
        job.wait(progress=False, timeout=60)
    assert err.value.job.data["status"] == "failed"
    assert "SolveDiverged" in job.data["error"]


def test_wait_rides_out_a_service_restart(tmp_path, make_spec):
    """The job of record is in SQL: a waiting client sees it finish on the restarted service."""
    spec = make_spec(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [101, 101]},
                     dt=0.01, tolerance=1e-12, max_iterations=300)
    with LocalService(data_dir=tmp_path, cwd=REPO) as first:
        port = first.port
        client = Client(first.url, token="")
        job = client.submit(spec)
    # the service is down now; wait() keeps polling while a new one starts on the same port
    result = {}
    # the restarted service loads its kernels before it answers: minutes on a slow machine
    waiter = threading.Thread(target=lambda: result.update(job=job.wait(progress=False, poll=0.2,
                                                                        outage=300)))
    waiter.start()
    time.sleep(1.0)
    assert waiter.is_alive()
    with LocalService(data_dir=tmp_path, cwd=REPO, port=port):
        waiter.join(timeout=300)
        assert not waiter.is_alive()
    assert result["job"].data["status"] == "succeeded"
    assert result["job"].result["iterations"] == 300


def test_wait_gives_up_after_the_outage_allowance(make_spec):
    job = Job(Client("http://127.0.0.1:9", timeout=1), "some-id", {"spec": make_spec()})
    started = time.monotonic()
    with pytest.raises(StriderError, match="cannot reach"):
        job.wait(progress=False, poll=0.1, outage=1.0)
    assert 1.0 <= time.monotonic() - started < 10


def test_run_experiment_fills_defaults_and_lists_choices(client):
    recipes = {e["name"]: e for e in client.experiments()}
    cost = next(p for p in recipes["martin2019_biped_policy"]["params"] if p["name"] == "cost")
    assert cost["choices"] == ["time", "force", "power"]
    job = client.run_experiment("martin2019_fig3_4", apex_divisions=11, angle_divisions=99)
    job.wait(timeout=300)
    assert job.data["spec"]["params"]["speed"] == 5.0  # a default, filled in by the service
    assert job.result["states"] == 11


def test_a_get_on_a_connection_the_server_closed_is_sent_again():
    """Found by probing (2026-12-20): after a 500 the server closes the kept-alive
    connection, and the client's next request on it failed as "cannot reach" (3 of 4 tries)
    though the service was up. A server here answers each connection's first request and
    drops its second unanswered; GETs go through, a POST is not sent twice."""
    import socket

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    seen = []

    def serve():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            with conn:
                for n in range(2):
                    request = b""
                    while b"\r\n\r\n" not in request:
                        chunk = conn.recv(65536)
                        if not chunk:
                            break
                        request += chunk
                    if not request:
                        break
                    seen.append(request.split(b" ", 2)[:2])
                    if n == 1:
                        break                         # dropped, unanswered
                    conn.sendall(b"HTTP/1.1 200 OK\r\ncontent-type: application/json\r\n"
                                 b"content-length: 2\r\nconnection: keep-alive\r\n\r\n{}")

    threading.Thread(target=serve, daemon=True).start()
    try:
        with Client(f"http://127.0.0.1:{server.getsockname()[1]}", token="") as client:
            assert client.get_json("/v1/health") == {}
            assert client.get_json("/v1/health") == {}          # dropped once, sent again
            assert [m for m, _ in seen] == [b"GET", b"GET", b"GET"]
            with pytest.raises(StriderError, match="cannot reach"):   # the second request
                client.request("POST", "/v1/jobs", json={})          # on its connection
            assert [m for m, _ in seen] == [b"GET", b"GET", b"GET", b"POST"]   # sent once
    finally:
        server.close()


def test_wait_keeps_its_timeout_while_the_service_is_down(make_spec):
    """Found by probing (2026-12-25): wait(timeout=2) waited out the 15 s outage allowance and
    raised the outage's error, not WaitTimeout."""
    job = Job(Client("http://127.0.0.1:9", timeout=1), "some-id", {"spec": make_spec()})
    started = time.monotonic()
    with pytest.raises(WaitTimeout, match="has not answered .* the 1.0 s timeout is over"):
        job.wait(progress=False, poll=0.1, timeout=1.0, outage=15.0)
    assert time.monotonic() - started < 5


def test_what_no_request_can_carry_is_a_strider_error(make_spec):
    """Found by probing (2026-12-25): each raised httpx's or Python's own exception."""
    with pytest.raises(StriderError, match="printable ASCII"):
        Client("http://127.0.0.1:9", token="é")
    with pytest.raises(StriderError, match="not a URL"):
        Client("http://[::1", timeout=1).models()
    with pytest.raises(StriderError, match="NaN or Infinity"):
        Client("http://127.0.0.1:9", timeout=1).submit(make_spec(dt=float("nan")))
    with pytest.raises(StriderError, match="z, ẋ and ż"):
        Job(Client("http://127.0.0.1:9", timeout=1), "some-id", {}).nearest(["a", 1, 2])


def test_an_answer_that_is_not_json_or_an_error_without_detail_reads_plainly():
    """Found by probing (2026-12-25): a 200 page of HTML (another web service at the address)
    raised JSONDecodeError; a 503 health body became the repr of a dict."""
    from http.server import BaseHTTPRequestHandler, HTTPServer

    class Answer(BaseHTTPRequestHandler):
        def do_GET(self):
            health = self.path.startswith("/v1/health")
            body = (b'{"status": "degraded", "database": "ok", "broker": "error: down"}' if health
                    else b"<html>a captive portal</html>")
            self.send_response(503 if health else 200)
            self.send_header("Content-Type", "application/json" if health else "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    server = HTTPServer(("127.0.0.1", 0), Answer)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        client = Client(f"http://127.0.0.1:{server.server_port}", timeout=5)
        with pytest.raises(StriderError, match="is not JSON .*a captive portal.*is this a Strider service"):
            client.jobs()
        with pytest.raises(StriderError) as err:
            client.health()
        assert err.value.status == 503
        assert err.value.message == "status: degraded; database: ok; broker: error: down"
        assert err.value.body["broker"] == "error: down"
    finally:
        server.shutdown()


def test_a_job_from_a_summary_listing_fetches_its_result(client, finished_job):
    """Found by probing (2026-12-25): its result read None, its artifacts were fetched."""
    job = next(j for j in client.all_jobs(view="summary") if j.id == finished_job["id"])
    assert "result" not in job.data
    assert job.result == finished_job["result"]
