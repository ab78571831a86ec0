"""`python -m api.serve` owns its worker processes: they stop when it stops, even when it is killed."""

import os
import signal
import sys
import time

import pytest

from tests.conftest import start_service

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def children(pid: int) -> list[int]:
    """Child processes of ``pid``, whichever of its threads started them."""
    found = []
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/children") as f:
            found += [int(p) for p in f.read().split()]
    return sorted(found)


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_workers_end_with_the_launcher(tmp_path, how):
    service = start_service(tmp_path / "launcher", workers=2)
    try:
        workers = children(service.proc.pid)
        assert len(workers) == 2 and all(alive(p) for p in workers)
        service.proc.send_signal(how)
        service.proc.wait(timeout=30)
        deadline = time.monotonic() + 20
        while any(alive(p) for p in workers):
            assert time.monotonic() < deadline, f"workers outlived the launcher ({how!r})"
            time.sleep(0.2)
    finally:
        service.stop()


def test_open_event_stream_does_not_hold_the_shutdown(tmp_path):
    import threading

    from tests.service.test_cancel_and_failure import LONG_SOLVE

    service = start_service(tmp_path / "streaming", workers=1)
    try:
        http = service.client()
        job_id = http.post("/v1/jobs", json=LONG_SOLVE).json()["id"]
        opened = threading.Event()

        def listen():
            try:
                with http.stream("GET", f"/v1/jobs/{job_id}/events", timeout=60) as response:
                    for _line in response.iter_lines():
                        opened.set()
            except Exception:  # noqa: BLE001 — the server going away ends the stream
                pass

        threading.Thread(target=listen, daemon=True).start()
        assert opened.wait(30)
        started = time.monotonic()
        service.proc.send_signal(signal.SIGTERM)
        service.proc.wait(timeout=40)
        assert time.monotonic() - started < 25
    finally:
        service.stop()


def test_a_worker_that_dies_is_started_again(tmp_path):
    """The launcher's workers were started once: one killed (out of memory, a crash) left
    the service with none, and queued jobs waited for good."""
    from tests.conftest import LINEAR_MIN_TIME, wait_status
    from tests.service.test_worker_registry import wait_for_workers

    service = start_service(tmp_path / "supervised", workers=1)
    try:
        with service.client() as http:
            [first] = http.get("/v1/workers").json()["workers"]
            [pid] = children(service.proc.pid)
            assert first["pid"] == pid
            os.kill(pid, signal.SIGKILL)
            [second] = wait_for_workers(http, lambda ws: len(ws) == 1 and ws[0]["pid"] != pid
                                        and ws[0]["state"] == "ready")
            assert second["name"] != first["name"] and children(service.proc.pid) == [second["pid"]]
            job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
            job = wait_status(http, job_id, {"succeeded", "failed"})
            assert job["status"] == "succeeded" and job["worker"] == second["name"]
            assert "worker 1 exited (status -9); starting it again" in service.log()
    finally:
        service.stop()
