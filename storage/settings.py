"""The one settings object of the service, read from ``STRIDER_*`` environment variables."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

GIB = 1024 ** 3


class Settings(BaseSettings):
    """Where the service keeps its state and how it is reached.

    Attributes:
        data_dir: root of everything stored locally (SQLite files, artifacts).
        database_url: SQLAlchemy URL of the job database; default a SQLite file in data_dir.
        broker_url: Celery broker; default kombu's SQLAlchemy transport on a SQLite file,
            so the embedded mode needs no Redis.
        queue: broker queue the jobs travel on (lets several deployments share one Redis).
        artifact_dir: folder of the Zarr arrays; default ``<data_dir>/artifacts``.
        api_token: when set, every endpoint but health needs ``Authorization: Bearer <token>``.
        max_table_bytes: memory budget of one job's tables; bigger grids are refused at submit.
        host, port: where the API listens.
        heartbeat_stale_s: a running job whose heartbeat is older is considered abandoned
            and may be claimed again (and resumed from its checkpoint).
        reenqueue_after_s: the API re-sends queued jobs whose last enqueue is older than this.
        checkpoint_every_s: how often a worker saves value/policy of a long solve.
        max_run_s: a job still running after this many seconds (per attempt) is stopped at
            its next check, like a cancel, and marked failed; unset: no limit.
        max_retries: how often a job is taken over from a worker that stopped beating; when
            its worker is lost once more the job fails, so a job that kills every worker
            it runs on (out of memory) does not take them down one after another.
    """

    model_config = SettingsConfigDict(env_prefix="STRIDER_", extra="ignore")

    data_dir: Path = Path("./var")
    database_url: str = ""
    broker_url: str = ""
    queue: str = "strider"
    artifact_dir: Path | None = None
    api_token: str | None = None
    max_table_bytes: int = Field(default=4 * GIB, gt=0)
    host: str = "127.0.0.1"
    port: int = 8000
    heartbeat_stale_s: float = 60.0
    reenqueue_after_s: float = 30.0
    checkpoint_every_s: float = 30.0
    max_run_s: float | None = Field(default=None, gt=0)
    max_retries: int = Field(default=3, ge=0)

    @model_validator(mode="after")
    def _derive_defaults(self) -> "Settings":
        data = self.data_dir.resolve()
        self.data_dir = data
        if not self.database_url:
            self.database_url = f"sqlite:///{data / 'strider.sqlite'}"
        if not self.broker_url:
            self.broker_url = f"sqla+sqlite:///{data / 'broker.sqlite'}"
        self.artifact_dir = (self.artifact_dir or data / "artifacts").resolve()
        if not self.api_token:
            self.api_token = None
        return self

    def ensure_dirs(self) -> None:
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.artifact_dir.mkdir(parents=True, exist_ok=True)


@lru_cache
def get_settings() -> Settings:
    return Settings()
