"""The room directory (issue 21): leases, worker heartbeats and the lease history, and each
room's fence (store.fencing; docs/decisions/room-directory.md).

Revision ID: 0003
Revises: 0002
"""

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"


def upgrade() -> None:
    with op.batch_alter_table("rooms") as batch:
        batch.add_column(sa.Column("fence", sa.BigInteger))
    op.create_table(
        "directory_leases",
        sa.Column("room_id", sa.String(64), primary_key=True),
        sa.Column("fence", sa.BigInteger, nullable=False),
        sa.Column("worker_id", sa.String(255)),
        sa.Column("expires_at", sa.Float, nullable=False),
    )
    op.create_table(
        "directory_workers",
        sa.Column("worker_id", sa.String(255), primary_key=True),
        sa.Column("public_url", sa.Text, nullable=False),
        sa.Column("internal_url", sa.Text, nullable=False),
        sa.Column("load", sa.Float, nullable=False),
        sa.Column("rooms", sa.Integer, nullable=False),
        sa.Column("seen_at", sa.Float, nullable=False),
        sa.Column("expires_at", sa.Float, nullable=False),
    )
    op.create_table(
        "directory_events",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("room_id", sa.String(64), nullable=False),
        sa.Column("worker_id", sa.String(255), nullable=False),
        sa.Column("fence", sa.BigInteger, nullable=False),
        sa.Column("kind", sa.String(16), nullable=False),
        sa.Column("at", sa.Float, nullable=False),
        sa.Column("expires_at", sa.Float, nullable=False),
    )
    op.create_index("directory_events_by_room", "directory_events", ["room_id", "id"])


def downgrade() -> None:
    op.drop_index("directory_events_by_room", "directory_events")
    for table in ("directory_events", "directory_workers", "directory_leases"):
        op.drop_table(table)
    with op.batch_alter_table("rooms") as batch:
        batch.drop_column("fence")
