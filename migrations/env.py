"""Alembic environment: migrates the database named by the settings (or by the caller)."""

from alembic import context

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


def run_online() -> None:
    with get_engine(url).connect() as connection:
        context.configure(connection=connection, target_metadata=Base.metadata,
                          render_as_batch=url.startswith("sqlite"))
        with context.begin_transaction():
            context.run_migrations()


if context.is_offline_mode():
    run_offline()
else:
    run_online()
