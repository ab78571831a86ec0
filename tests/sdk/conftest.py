"""A real local service (API + Celery worker, SQLite, temp data folder) for the SDK tests."""

import copy

import pytest

from strider import Client
from tests.conftest import LINEAR_MIN_TIME as SPEC  # 41×41 double integrator: well under a second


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
    """A job that runs for minutes unless cancelled (a tolerance it never reaches; at this dt
    the residual takes some 25 000 sweeps to reach the float32 tables' floor)."""
    return _spec(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [401, 401]},
                 dt=0.0005, tolerance=1e-12, max_iterations=100000)


@pytest.fixture(scope="session")
def service(local_service):
    return local_service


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
