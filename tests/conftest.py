"""Shared fixtures: real Strider services (API under uvicorn + real Celery worker processes)
started as subprocesses on a free port with a temporary data folder.

``sqlite_service`` is the embedded mode (SQLite + kombu's SQLAlchemy broker);
``postgres_service`` uses this machine's Postgres (fresh schema in db ``test``) and Redis
(a queue of its own). One of each is shared by the whole test session.
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

from api.serve import die_with_parent

ROOT = Path(__file__).resolve().parent.parent
PG_ADMIN_URL = os.environ.get("STRIDER_TEST_PG", "postgresql://postgres@127.0.0.1:5432/test")
REDIS_URL = os.environ.get("STRIDER_TEST_REDIS", "redis://127.0.0.1:6379/0")

LINEAR_MIN_TIME = {
    "kind": "dp",
    "model": {"name": "linear", "params": {"A": [[0, 1], [0, 0]], "B": [[0], [1]]}},
    "grid": {"lower": [-3, -3], "upper": [3, 3], "divisions": [41, 41]},
    "actions": {"lower": [-1], "upper": [1], "divisions": [3]},
    "cost": {"type": "min_time", "target": {"lower": [-0.2, -0.2], "upper": [0.2, 0.2]}},
    "dt": 0.05, "tolerance": 1e-6, "max_iterations": 5000,
}

# Passes every check the API makes, but its values overflow in the first sweeps: the worker
# records the job as failed with SolveDiverged.
DIVERGING = {**LINEAR_MIN_TIME,
             "model": {"name": "linear", "params": {"A": [[1e9, 0], [0, 0]], "B": [[0], [1]]}},
             "cost": {"type": "discounted", "gamma": 0.9}, "substeps": 2}


@pytest.fixture
def failing_job(service) -> str:
    """Id of a job, submitted over HTTP to whichever ``service`` the test uses, that fails."""
    response = httpx.post(f"{service.url}/v1/jobs", json=DIVERGING, timeout=30)
    assert response.status_code == 202, response.text
    return response.json()["id"]


_COMPILED = []


def compile_kernels() -> None:
    """Compile every solver kernel into Numba's on-disk cache here, once, before the first
    service starts. On a fresh checkout the launcher's own warm-up compiles them before the
    service answers, which on a slow machine takes minutes (about 4 on a 2.0 GHz Xeon VM),
    inside one test's start-up wait; from the cache every later launcher and worker loads
    them in seconds."""
    if not _COMPILED:
        from core.warm_up import warm_up

        warm_up()
        _COMPILED.append(True)


def wait_workers_ready(url: str, count: int = 1, timeout: float = 300) -> None:
    """Until ``count`` workers have loaded their kernels (health's ``workers.ready``): a
    worker's start takes 10-40 s on a slow CI machine, which no job's timing should hold."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        workers = httpx.get(f"{url}/v1/health", timeout=10).json().get("workers") or {}
        if workers.get("ready", 0) >= count:
            return
        time.sleep(0.3)
    raise RuntimeError(f"{count} worker(s) not ready after {timeout}s")


@pytest.fixture(scope="session")
def local_service():
    """The embedded service as a user starts it (``strider.local.LocalService``), shared by the
    SDK and browser suites."""
    from strider.local import LocalService

    compile_kernels()
    with LocalService(cwd=ROOT) as svc:
        wait_workers_ready(svc.url)
        yield svc


@pytest.fixture(scope="session")
def token_service():
    """Another embedded service, with STRIDER_API_TOKEN set."""
    from strider.local import LocalService

    compile_kernels()
    with LocalService(cwd=ROOT, token="test-token") as svc:
        wait_workers_ready(svc.url)
        yield svc


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Service:
    """A running API (and its workers) in a subprocess."""

    url: str
    env: dict
    data_dir: Path
    log_path: Path
    proc: subprocess.Popen | None = None
    extra: list[subprocess.Popen] = field(default_factory=list)

    @property
    def database_url(self) -> str:
        return (self.env.get("STRIDER_DATABASE_URL")
                or f"sqlite:///{self.data_dir.resolve() / 'strider.sqlite'}")

    @property
    def broker_url(self) -> str:
        return (self.env.get("STRIDER_BROKER_URL")
                or f"sqla+sqlite:///{self.data_dir.resolve() / 'broker.sqlite'}")

    @property
    def queue(self) -> str:
        return self.env.get("STRIDER_QUEUE", "strider")

    def client(self, token: str | None = None) -> httpx.Client:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        return httpx.Client(base_url=self.url, timeout=30, headers=headers)

    def wait_healthy(self, timeout: float = 300, statuses=(200,)) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc is not None and self.proc.poll() is not None:
                raise RuntimeError(f"service exited ({self.proc.returncode}):\n{self.log()}")
            try:
                if httpx.get(f"{self.url}/v1/health", timeout=10).status_code in statuses:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.3)
        raise RuntimeError(f"service not healthy after {timeout}s:\n{self.log()}")

    def wait_workers_ready(self, count: int) -> None:
        try:
            wait_workers_ready(self.url, count)
        except RuntimeError as exc:
            raise RuntimeError(f"{exc}:\n{self.log()}") from None

    def start_worker(self) -> subprocess.Popen:
        """An extra ``python -m workers`` process on the same settings."""
        log = open(self.data_dir / f"worker-{len(self.extra)}.log", "ab")
        proc = subprocess.Popen([sys.executable, "-m", "workers"], cwd=ROOT, env=self.env,
                                stdout=log, stderr=subprocess.STDOUT, preexec_fn=die_with_parent)
        self.extra.append(proc)
        return proc

    def stop_workers(self) -> None:
        """Stop the workers started with ``start_worker``."""
        for proc in self.extra:
            if proc.poll() is None:
                proc.terminate()
        for proc in self.extra:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        self.extra.clear()

    def log(self) -> str:
        text = self.log_path.read_text(errors="replace") if self.log_path.exists() else ""
        return text[-8000:]

    def stop(self) -> None:
        for proc in [*self.extra, self.proc]:
            if proc is not None and proc.poll() is None:
                proc.terminate()
        for proc in [*self.extra, self.proc]:
            if proc is None:
                continue
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def start_service(data_dir: Path, env: dict | None = None, workers: int = 1,
                  healthy: bool = True) -> Service:
    """Start ``python -m api.serve``; wait until health answers (200, or anything if not
    ``healthy``) and, when healthy, until its workers are ready."""
    compile_kernels()
    data_dir.mkdir(parents=True, exist_ok=True)
    port = free_port()
    inherited = {k: v for k, v in os.environ.items() if not k.startswith("STRIDER_")}
    full_env = {**inherited, "STRIDER_DATA_DIR": str(data_dir), "STRIDER_HOST": "127.0.0.1",
                "STRIDER_PORT": str(port), "PYTHONUNBUFFERED": "1", **(env or {})}
    service = Service(f"http://127.0.0.1:{port}", full_env, data_dir, data_dir / "service.log")
    log = open(service.log_path, "ab")
    service.proc = subprocess.Popen([sys.executable, "-m", "api.serve", "--workers", str(workers),
                                     "--log-level", "warning"],
                                    cwd=ROOT, env=full_env, stdout=log, stderr=subprocess.STDOUT,
                                    preexec_fn=die_with_parent)
    try:
        service.wait_healthy(statuses=(200,) if healthy else (200, 503))
        if healthy and workers:
            service.wait_workers_ready(workers)
    except Exception:
        service.stop()
        raise
    return service


def wait_status(client: httpx.Client, job_id: str, statuses, timeout: float = 240) -> dict:
    statuses = {statuses} if isinstance(statuses, str) else set(statuses)
    deadline = time.monotonic() + timeout
    while True:
        job = client.get(f"/v1/jobs/{job_id}").json()
        if job["status"] in statuses:
            return job
        if time.monotonic() > deadline:
            raise AssertionError(f"job {job_id} still {job['status']} after {timeout}s: {job}")
        time.sleep(0.2)


def postgres_or_skip() -> None:
    """Postgres and Redis are required under CI (.ci/run starts them); elsewhere they may be absent."""
    try:
        import psycopg
        import redis
        psycopg.connect(PG_ADMIN_URL, connect_timeout=3).close()
        redis.Redis.from_url(REDIS_URL, socket_connect_timeout=3).ping()
    except Exception as exc:  # noqa: BLE001
        if os.environ.get("CI"):
            raise
        pytest.skip(f"Postgres/Redis not reachable ({exc}); .ci/run starts them")


@contextlib.contextmanager
def fresh_pg_schema():
    """A new, empty schema in db ``test``, dropped afterwards; yields a SQLAlchemy URL using it."""
    postgres_or_skip()
    import psycopg
    name = f"strider_test_{uuid.uuid4().hex[:10]}"
    with psycopg.connect(PG_ADMIN_URL, autocommit=True) as conn:
        conn.execute(f'CREATE SCHEMA "{name}"')
    url = PG_ADMIN_URL.replace("postgresql://", "postgresql+psycopg://", 1)
    try:
        yield f"{url}?options=-csearch_path%3D{name}"
    finally:
        with psycopg.connect(PG_ADMIN_URL, autocommit=True) as conn:
            conn.execute(f'DROP SCHEMA "{name}" CASCADE')


@pytest.fixture(scope="session")
def pg_schema():
    with fresh_pg_schema() as url:
        yield url


@pytest.fixture(scope="session")
def sqlite_service(tmp_path_factory):
    service = start_service(tmp_path_factory.mktemp("strider-sqlite"))
    yield service
    service.stop()


@pytest.fixture(scope="session")
def postgres_service(tmp_path_factory, pg_schema):
    env = {"STRIDER_DATABASE_URL": pg_schema, "STRIDER_BROKER_URL": REDIS_URL,
           "STRIDER_QUEUE": f"strider-test-{uuid.uuid4().hex[:8]}"}
    service = start_service(tmp_path_factory.mktemp("strider-pg"), env)
    yield service
    service.stop()
    import redis
    client = redis.Redis.from_url(REDIS_URL)
    client.delete(env["STRIDER_QUEUE"], *client.keys(f"_kombu.binding*.{env['STRIDER_QUEUE']}"))


@pytest.fixture(params=["sqlite", "postgres"])
def service(request) -> Service:
    """Each backend in turn."""
    return request.getfixturevalue(f"{request.param}_service")
