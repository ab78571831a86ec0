"""The strider command line, run as a subprocess (the installed console script)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from strider import Client, cli

REPO = Path(__file__).resolve().parents[2]
STRIDER = Path(sys.executable).with_name("strider")


def run(*args, url=None, env=None, check=True):
    full_env = {k: v for k, v in os.environ.items() if not k.startswith("STRIDER_")}
    full_env.update(env or {})
    cmd = [str(STRIDER), *(["--url", url] if url else []), *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=full_env, timeout=180)
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}")
    return proc


@pytest.fixture
def spec_file(tmp_path, make_spec):
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(make_spec()))
    return path


def test_submit_wait_prints_id_then_result(service, spec_file):
    out = run("submit", str(spec_file), "--wait", "--quiet", url=service.url).stdout
    job_id, _, rest = out.partition("\n")
    result = json.loads(rest)
    assert result["converged"] is True and result["states"] == 41 * 41
    shown = json.loads(run("show", job_id, url=service.url).stdout)
    assert shown["id"] == job_id and shown["status"] == "succeeded"


def test_submit_wait_draws_a_progress_bar(service, spec_file):
    proc = run("submit", str(spec_file), "--wait", url=service.url)
    assert "residual=" in proc.stderr and "it/s" in proc.stderr


def test_jobs_lists_and_filters(service, finished_job):
    url = service.url
    listing = run("jobs", url=url).stdout.splitlines()
    assert listing[0].split()[:3] == ["ID", "KIND", "STATUS"]
    row = next(line for line in listing if line.startswith(finished_job["id"]))
    assert row.split()[1:3] == ["dp", "succeeded"]
    assert finished_job["id"] in run("jobs", "--status", "succeeded", "--kind", "dp", url=url).stdout
    assert finished_job["id"] not in run("jobs", "--status", "failed", url=url).stdout


def test_jobs_prints_the_next_page_of_the_same_listing(service, finished_job):
    """Found by probing (2026-12-25): the printed next-page command dropped the filters and
    the limit, so it listed 100 jobs of every status."""
    first = run("jobs", "--status", "succeeded", "--limit", "1", url=service.url)
    hint = first.stderr.strip().splitlines()[-1]
    assert hint.startswith("older jobs: strider jobs --status succeeded --limit 1 --cursor "), hint
    second = run(*hint.removeprefix("older jobs: strider ").split(), url=service.url).stdout
    rows = second.splitlines()[1:]
    assert len(rows) <= 1 and all(r.split()[2] == "succeeded" for r in rows)
    assert first.stdout.splitlines()[1].split()[0] not in second


def test_a_download_to_a_path_it_cannot_write_is_a_one_line_error(service, finished_job, tmp_path):
    """Found by probing (2026-12-25): a missing folder or a folder as the target ended in a
    Python traceback."""
    for target in (tmp_path / "no-folder" / "v.npy", tmp_path):
        proc = run("download", finished_job["id"], "value", "-o", str(target), url=service.url,
                   check=False)
        assert proc.returncode == 1 and proc.stderr.startswith("error: "), proc.stderr
        assert "Traceback" not in proc.stderr and str(target) in proc.stderr


def test_url_from_environment(service, finished_job):
    out = run("show", finished_job["id"], env={"STRIDER_URL": service.url}).stdout
    assert json.loads(out)["status"] == "succeeded"


def test_download_writes_the_npy(service, finished_job, tmp_path):
    target = tmp_path / "value.npy"
    out = run("download", finished_job["id"], "value", "-o", str(target), url=service.url).stdout
    assert "float32 [41, 41]" in out
    array = np.load(target)
    assert array.shape == (41, 41) and array[20, 20] == 0
    # found by probing (2026-12-19): np.save appended .npy to a name without it
    bare, as_json = tmp_path / "value", tmp_path / "value.json"
    for target in (bare, as_json):
        run("download", finished_job["id"], "value", "-o", str(target), url=service.url)
    np.testing.assert_array_equal(np.load(bare), array)
    assert not (tmp_path / "value.npy.npy").exists() and not (tmp_path / "value.json.npy").exists()
    data = json.loads(as_json.read_text())
    assert data["shape"] == [41, 41] and data["axes"][0]["divisions"] == 41
    np.testing.assert_array_equal(np.asarray(data["data"], dtype=np.float32), array)


def test_json_downloads_write_non_finite_values_as_null():
    from strider.job import Artifact

    artifact = Artifact("x", np.array([[1.5, np.nan], [np.inf, -2.0]]), [], {"shape": [2, 2]})
    assert json.loads(cli.artifact_json(artifact))["data"] == [[1.5, None], [None, -2.0]]


def test_models_lists_both(service):
    out = run("models", url=service.url).stdout
    assert out.startswith("pendulum:") or "\npendulum:" in out
    assert "linear: state 2, action 1" in out
    assert "five_link (ddp): state 10, control 4, disturbance 5" in out


def test_workers_lists_the_live_worker_and_the_client_sees_the_same(service):
    import time

    from strider import Client

    deadline = time.monotonic() + 120           # the embedded service starts one
    with Client(service.url) as client:
        while not (found := client.workers()) and time.monotonic() < deadline:
            time.sleep(0.2)
    [worker] = found
    assert worker["state"] in ("starting", "ready")
    lines = run("workers", url=service.url).stdout.splitlines()
    assert lines[0].split() == ["NAME", "STATE", "HOST", "PID", "JOB", "LAST", "BEAT"]
    assert lines[1].split()[0] == worker["name"] and str(worker["pid"]) in lines[1].split()


def test_mjcf_writes_the_model_file(service, tmp_path):
    target = tmp_path / "leg.xml"
    run("mjcf", "swing_leg", "--params", '{"shank_mass": 0.1}', "-o", str(target), url=service.url)
    assert '<mujoco model="swing_leg">' in target.read_text() and 'mass="0.1"' in target.read_text()
    proc = run("mjcf", "hexapod", url=service.url, check=False)
    assert proc.returncode == 1 and "no MJCF for model 'hexapod'" in proc.stderr


def test_cancel_a_running_job(service, tmp_path, slow_spec):
    path = tmp_path / "slow.json"
    path.write_text(json.dumps(slow_spec))
    job_id = run("submit", str(path), url=service.url).stdout.strip()
    said = run("cancel", job_id, url=service.url).stdout
    assert said.startswith(job_id) and ("cancel requested (running)" in said or "cancelled" in said)
    proc = run("submit", str(path), "--wait", "--timeout", "0.5", "--quiet", url=service.url, check=False)
    assert proc.returncode == 3 and "after 0.5 s" in proc.stderr
    run("cancel", proc.stdout.strip(), url=service.url)
    for _ in range(100):
        status = json.loads(run("show", job_id, url=service.url).stdout)["status"]
        if status == "cancelled":
            break
    assert status == "cancelled"


def test_an_unreadable_spec_file_exits_2_with_a_message(service, tmp_path):
    """Found by probing (2026-12-20): a Python traceback instead."""
    proc = run("submit", str(tmp_path / "missing.json"), url=service.url, check=False)
    assert (proc.returncode, proc.stderr.strip()) == (
        2, f"error: cannot read the spec file {tmp_path / 'missing.json'}: No such file or directory")
    broken = tmp_path / "broken.json"
    broken.write_text('{"kind": "dp",')
    proc = run("submit", str(broken), url=service.url, check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"error: the spec in {broken} is not JSON: ")
    proc = run("mjcf", "swing_leg", "--params", "bad", url=service.url, check=False)
    assert proc.returncode == 2 and proc.stderr.startswith("error: --params: not JSON")


def test_nan_a_byte_order_mark_and_an_interrupted_wait(service, tmp_path, make_spec, slow_spec):
    """Found by probing (2026-12-25): NaN in a spec or a parameter, and Ctrl-C during --wait,
    ended in tracebacks; a spec file with a byte-order mark was 'not JSON'."""
    nan = tmp_path / "nan.json"
    nan.write_text('{"kind": "dp", "dt": NaN}')
    proc = run("submit", str(nan), url=service.url, check=False)
    assert proc.returncode == 2 and "NaN is not a JSON number" in proc.stderr
    proc = run("experiment", "morimoto2003_swing_leg", "dt=Infinity", url=service.url, check=False)
    assert proc.returncode == 2 and "'dt': Infinity is not a JSON number" in proc.stderr
    bom = tmp_path / "bom.json"
    bom.write_bytes(b"\xef\xbb\xbf" + json.dumps(make_spec()).encode())
    assert len(run("submit", str(bom), url=service.url).stdout.strip()) > 0
    slow = tmp_path / "slow.json"
    slow.write_text(json.dumps(slow_spec))
    full_env = {k: v for k, v in os.environ.items() if not k.startswith("STRIDER_")}
    waiting = subprocess.Popen([str(STRIDER), "--url", service.url, "submit", str(slow), "--wait",
                                "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=full_env,
                               # a shell's background job (CI's) ignores SIGINT, and so would
                               # the command: as from a terminal, it takes the default
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    job_id = waiting.stdout.readline().strip()
    time.sleep(1.0)
    waiting.send_signal(signal.SIGINT)     # as Ctrl-C sends
    out, err = waiting.communicate(timeout=60)
    assert waiting.returncode == 130 and "Traceback" not in err
    assert f"stopped waiting; job {job_id} goes on (strider cancel {job_id} stops it)" in err
    assert json.loads(run("show", job_id, url=service.url).stdout)["status"] in ("queued", "running")
    run("cancel", job_id, url=service.url)
    with Client(service.url, token="") as c:
        for _ in range(240):
            if c.job(job_id).status() == "cancelled":
                break
            time.sleep(0.5)
    # found by the same probe: a second cancel read "cancelled", like the first
    assert run("cancel", job_id, url=service.url).stdout.strip() == \
        f"{job_id}: cancelled already, nothing to cancel"


def test_download_to_a_pipe(service, finished_job):
    """Found by probing (2026-12-25): np.save seeks, so -o /dev/stdout into a pipe failed."""
    proc = subprocess.run(f"{STRIDER} --url {service.url} download {finished_job['id']} value "
                          f"-o /dev/stdout | cat", shell=True, capture_output=True, timeout=180)
    assert proc.returncode == 0 and proc.stdout.startswith(b"\x93NUMPY"), proc.stderr


def test_bad_spec_exits_1_with_the_server_message(service, tmp_path, make_spec):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(make_spec(model={"name": "no-such-model", "params": {}})))
    proc = run("submit", str(path), url=service.url, check=False)
    assert proc.returncode == 1
    assert "422" in proc.stderr and "unknown model 'no-such-model'" in proc.stderr


def test_token_flag_and_environment(token_service):
    url = token_service.url
    refused = run("models", url=url, check=False)
    assert refused.returncode == 1 and "401" in refused.stderr
    assert "linear" in run("--token", token_service.token, "models", url=url).stdout
    assert "linear" in run("models", url=url, env={"STRIDER_API_TOKEN": token_service.token}).stdout


def test_serve_hands_its_arguments_to_the_service():
    proc = run("serve", "--help", env={"PYTHONPATH": str(REPO)})
    assert "--port" in proc.stdout and "--workers" in proc.stdout
    proc = run("worker", "--help", env={"PYTHONPATH": str(REPO)})
    assert "strider worker" in proc.stdout and "--name" in proc.stdout


def test_serve_without_the_service_says_so(monkeypatch, capsys):
    for name in ("api", "api.serve", "workers", "workers.__main__"):
        monkeypatch.setitem(sys.modules, name, None)  # as if the service were not installed
    assert cli.main(["serve"]) == 2
    assert "not installed" in capsys.readouterr().err
    assert cli.main(["worker", "--name", "w"]) == 2
    assert "strider worker" in capsys.readouterr().err


def test_experiment_command_lists_recipes_and_runs_one_with_key_value_params(service):
    listed = run("experiment", url=service.url).stdout
    assert "martin2019_basins" in listed and "martin2019_fig3_4" in listed
    out = run("experiment", "martin2019_fig3_4", "apex_divisions=11", "angle_divisions=99",
              "--wait", "--quiet", url=service.url).stdout
    job_id, _, rest = out.partition("\n")
    result = json.loads(rest)
    assert result["states"] == 11 and result["mean_abs_deg"] < 0.59
    bad = run("experiment", "martin2019_basins", "leg_high=1.05", url=service.url, check=False)
    assert bad.returncode != 0 and "rest length" in bad.stderr


def test_delete_removes_a_finished_job(service, spec_file):
    job_id = run("submit", str(spec_file), "--wait", "--quiet", url=service.url).stdout.split("\n")[0]
    out = run("delete", job_id, url=service.url).stdout
    assert out.startswith(f"{job_id}: deleted (") and "MB of artifacts freed" in out
    gone = run("show", job_id, url=service.url, check=False)
    assert gone.returncode == 1 and "no job" in gone.stderr


@pytest.mark.parametrize("argv, handed", [
    (["serve", "--port", "8001", "--workers", "0"], ["--port", "8001", "--workers", "0"]),
    (["--url", "http://x", "worker", "--name", "w1"], ["--name", "w1"]),
    (["--token=t", "serve", "--host", "0.0.0.0"], ["--host", "0.0.0.0"]),
])
def test_serve_and_worker_get_their_options_as_typed(monkeypatch, argv, handed):
    """Found by probing (2026-12-25): `strider serve --port 8001` exited 2 ("expected one
    argument"): the options reached the service as ["8001", "--port"]."""
    import api.serve
    import workers.__main__
    seen = []
    for module in (api.serve, workers.__main__):
        monkeypatch.setattr(module, "main", lambda args: seen.append(args) or 0)
    assert cli.main(argv) == 0
    assert seen == [handed]


def test_a_reader_that_leaves_the_pipe_early_is_no_error():
    """Found by probing (2026-12-25): `strider show ID | head` printed "error: [Errno 32]
    Broken pipe" and exited 1, the status of a refusal or a failed job; a small output met the
    closed pipe at exit instead ("Exception ignored ... BrokenPipeError", status 120)."""
    child = ("import sys\n"
             "from strider import cli, job\n"
             "big = {'id': 'j', 'status': 'succeeded', 'result': {'x': ['y' * 100] * 20000}}\n"
             "job.Job.refresh = lambda self: (setattr(self, 'data', big), self)[1]\n"
             "sys.exit(cli.main(['--url', 'http://127.0.0.1:1', 'show', 'j']))\n")
    proc = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    assert proc.stdout.read(10) == b'{\n  "id": '
    proc.stdout.close()                 # as head does once it has its lines
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141 and err == "", err
