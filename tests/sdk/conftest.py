"""A real local service (API + Celery worker, SQLite, temp data folder) for the SDK tests."""

import copy
from pathlib import Path

import pytest

from strider import Client
from strider.local import LocalService

REPO = Path(__file__).resolve().parents[2]
TOKEN = "sdk-test-token"

# A 41×41 minimum-time double integrator: converges in well under a second.
SPEC = {"kind": "dp", "model": {"name": "linear", "params": {"A": [[0, 1], [0, 0]], "B": [[0], [1]]}},
        "grid": {"lower": [-3, -3], "upper": [3, 3], "divisions": [41, 41]},
        "actions": {"lower": [-1], "upper": [1], "divisions": [3]},
        "cost": {"type": "min_time", "target": {"lower": [-0.2, -0.2], "upper": [0.2, 0.2]}},
        "dt": 0.05, "tolerance": 1e-5, "max_iterations": 5000}


def _spec(**changes) -> dict:
    out = copy.deepcopy(SPEC)
    out.update(copy.deepcopy(changes))
    return out


@pytest.fixture
def make_spec():
    """``make_spec(**top_level_keys)``: SPEC with those keys replaced."""
    return _spec


@pytest.fixture
def slow_spec():
    """A job that runs for minutes unless cancelled (a tolerance it never reaches)."""
    return _spec(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [401, 401]},
                 dt=0.01, tolerance=1e-12, max_iterations=100000)


@pytest.fixture(scope="session")
def service():
    with LocalService(cwd=REPO) as svc:
        yield svc


@pytest.fixture(scope="session")
def token_service():
    with LocalService(cwd=REPO, token=TOKEN) as svc:
        yield svc


@pytest.fixture
def client(service, monkeypatch):
    monkeypatch.delenv("STRIDER_API_TOKEN", raising=False)
    with Client(service.url) as c:
        yield c


@pytest.fixture(scope="session")
def finished_job(service):
    """One solved SPEC job shared by the read-only tests."""
    with Client(service.url, token="") as c:
        job = c.submit(SPEC).wait(progress=False, timeout=120)
    return job.data
