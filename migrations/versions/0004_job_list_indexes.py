"""Indexes for filtered job lists, newest first: (status, created_at, id) and (kind,
created_at, id). Without them a list filtered by status or kind sorted every matching job.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-20
"""

from alembic import op

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_index("ix_jobs_status_created_at", "jobs", ["status", "created_at", "id"])
    op.create_index("ix_jobs_kind_created_at", "jobs", ["kind", "created_at", "id"])


def downgrade() -> None:
    op.drop_index("ix_jobs_kind_created_at", table_name="jobs")
    op.drop_index("ix_jobs_status_created_at", table_name="jobs")
