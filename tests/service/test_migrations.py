"""The Alembic migrations create (and drop) the tables on SQLite and Postgres."""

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
