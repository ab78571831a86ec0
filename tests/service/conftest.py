"""Fixtures of the service tests that need a migrated database but no running service."""

import pytest

from storage.db import session_for
from storage.migrate import upgrade
from tests.conftest import fresh_pg_schema


@pytest.fixture(params=["sqlite", "postgres"])
def session(request, tmp_path):
    """A session on a freshly migrated database, once on SQLite and once on Postgres."""
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path / 'fresh.sqlite'}"
        upgrade(url)
        with session_for(url) as s:
            yield s
        return
    with fresh_pg_schema() as url:
        upgrade(url)
        with session_for(url) as s:
            yield s
