"""Alembic environment: migrates the database named by the settings (or by the caller)."""

from alembic import context
from sqlalchemy import text

from storage.db import get_engine
from storage.models import Base
from storage.settings import Settings

config = context.config
url = config.attributes.get("database_url")
if not url:  # the alembic CLI: use the service's settings
    settings = Settings()
    settings.ensure_dirs()
    url = settings.database_url


def run_offline() -> None:
    context.configure(url=url, target_metadata=Base.metadata, literal_binds=True,
                      render_as_batch=url.startswith("sqlite"))
    with context.begin_transaction():
        context.run_migrations()


# any fixed key: the lock serialises the migrations of services starting on one database
MIGRATION_LOCK = 1_946_318_001


def run_online() -> None:
    with get_engine(url).connect() as connection:
        context.configure(connection=connection, target_metadata=Base.metadata,
                          render_as_batch=url.startswith("sqlite"))
        with context.begin_transaction():
            if connection.dialect.name == "postgresql":
                # two launchers on one empty database both created alembic_version, and
                # one died; the second now waits, then finds the schema current
                connection.execute(text("SELECT pg_advisory_xact_lock(:key)"),
                                   {"key": MIGRATION_LOCK})
            context.run_migrations()


if context.is_offline_mode():
    run_offline()
else:
    run_online()
