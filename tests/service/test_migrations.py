"""The Alembic migrations create (and drop) the tables on SQLite and Postgres."""

import pytest
from sqlalchemy import create_engine, inspect

from storage.migrate import upgrade
from storage.models import Base
from tests.conftest import fresh_pg_schema


def check_schema(url: str) -> None:
    upgrade(url)
    engine = create_engine(url)
    inspector = inspect(engine)
    assert {"jobs", "artifacts", "workers", "alembic_version"} <= set(inspector.get_table_names())
    for table in ("jobs", "artifacts", "workers"):
        # The migration and the ORM agree column for column.
        migrated = {c["name"] for c in inspector.get_columns(table)}
        assert migrated == set(Base.metadata.tables[table].columns.keys())
    fks = inspector.get_foreign_keys("artifacts")
    assert fks and fks[0]["referred_table"] == "jobs"
    upgrade(url)  # idempotent: a restart runs it again
    engine.dispose()


def test_sqlite(tmp_path):
    check_schema(f"sqlite:///{tmp_path / 'fresh.sqlite'}")


def test_postgres():
    with fresh_pg_schema() as url:
        engine = create_engine(url)
        assert inspect(engine).get_table_names() == []
        engine.dispose()
        check_schema(url)


def test_downgrade_removes_tables(tmp_path):
    from alembic import command

    from storage.migrate import alembic_config

    url = f"sqlite:///{tmp_path / 'down.sqlite'}"
    upgrade(url)
    command.downgrade(alembic_config(url), "base")
    assert not {"jobs", "artifacts", "workers"} & set(inspect(create_engine(url)).get_table_names())


def test_orm_and_migration_agree(tmp_path):
    from alembic import command

    from storage.migrate import alembic_config

    url = f"sqlite:///{tmp_path / 'check.sqlite'}"
    upgrade(url)
    command.check(alembic_config(url))  # raises when autogenerate would emit operations


def test_an_existing_database_keeps_its_jobs_through_the_upgrade(tmp_path):
    keeps_its_jobs(f"sqlite:///{tmp_path / 'old.sqlite'}")
    with fresh_pg_schema() as url:
        keeps_its_jobs(url)


def keeps_its_jobs(url: str) -> None:
    from alembic import command
    from sqlalchemy import text

    from storage.migrate import alembic_config

    command.upgrade(alembic_config(url), "0001")
    engine = create_engine(url)
    with engine.begin() as conn:
        conn.execute(text("INSERT INTO jobs (id, kind, spec, spec_hash, status, created_at, "
                          "attempts) VALUES ('j1', 'dp', '{}', 'h', 'succeeded', "
                          "'2026-12-12 00:00:00', 2)"))
    upgrade(url)
    with engine.connect() as conn:
        row = conn.execute(text("SELECT status, attempts, retries FROM jobs")).one()
    assert tuple(row) == ("succeeded", 2, 0)
    engine.dispose()


def test_services_migrating_one_empty_database_at_once_all_start():
    """Found by probing (2026-12-25): two launchers on one empty Postgres database both
    created alembic_version, and one died of a duplicate key (2 of 3 tries)."""
    import subprocess
    import sys

    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    for _ in range(3):
        with fresh_pg_schema() as url:
            code = f"from storage.migrate import upgrade; upgrade({url!r})"
            runs = [subprocess.Popen([sys.executable, "-c", code], cwd=repo,
                                     stderr=subprocess.PIPE, text=True) for _ in range(3)]
            for run in runs:
                assert run.wait(timeout=120) == 0, run.stderr.read()
            assert {"jobs", "workers"} <= set(inspect(create_engine(url)).get_table_names())


@pytest.mark.parametrize("database", ["sqlite", "postgres"])
def test_health_names_a_database_that_is_not_migrated(tmp_path, database):
    """Found by probing (2026-12-25): health said ok on an empty database, while every job
    endpoint answered a bare 500."""
    import contextlib

    with (fresh_pg_schema() if database == "postgres" else contextlib.nullcontext(None)) as url:
        _unmigrated_then_migrated(tmp_path, url)


def _unmigrated_then_migrated(tmp_path, url):
    from fastapi.testclient import TestClient

    from api.app import create_app
    from storage.settings import Settings

    settings = Settings(data_dir=tmp_path, **({"database_url": url} if url else {}))
    with TestClient(create_app(settings)) as http:
        health = http.get("/v1/health")
        assert health.status_code == 503
        assert "the schema is at revision none (no tables)" in health.json()["database"]
        for method, path in (("GET", "/v1/jobs"), ("GET", "/v1/jobs/abc"), ("POST", "/v1/jobs")):
            answer = http.request(method, path, json={"kind": "experiment",
                                                      "name": "morimoto2003_swing_leg"})
            assert answer.status_code == 503, (path, answer.text)
            assert answer.json()["detail"].startswith("the job database is not migrated")
        upgrade(settings.database_url)
        assert http.get("/v1/health").json()["database"] == "ok"
