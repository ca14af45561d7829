"""Recorded sessions: sessions, their input chunks, keyframes, state hashes and users (issue 19).

Revision ID: 0002
Revises: 0001
"""

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"


def _session_id() -> sa.Column:
    return sa.Column(
        "session_id",
        sa.String(64),
        sa.ForeignKey("sessions.id", ondelete="CASCADE"),
        primary_key=True,
    )


def upgrade() -> None:
    op.create_table(
        "sessions",
        sa.Column("id", sa.String(64), primary_key=True),
        sa.Column("room_id", sa.String(64), nullable=False),
        sa.Column("owner_id", sa.String(32), nullable=False),
        sa.Column("source", sa.Text, nullable=False),
        sa.Column("material", sa.Text),
        sa.Column("options", sa.Text, nullable=False),
        sa.Column("engine", sa.String(128), nullable=False),
        sa.Column("started_at", sa.Float, nullable=False),
        sa.Column("ended_at", sa.Float),
        sa.Column("start_tick", sa.Integer, nullable=False),
        sa.Column("end_tick", sa.Integer, nullable=False),
        sa.Column("complete", sa.Boolean, nullable=False),
        sa.Column("assessment", sa.Text),
    )
    op.create_index("sessions_by_room", "sessions", ["room_id", "started_at"])
    op.create_table(
        "session_chunks",
        _session_id(),
        sa.Column("number", sa.Integer, primary_key=True),
        sa.Column("first_index", sa.Integer, nullable=False),
        sa.Column("end_index", sa.Integer, nullable=False),
        sa.Column("end_tick", sa.Integer, nullable=False),
        sa.Column("inputs", sa.LargeBinary, nullable=False),
    )
    op.create_table(
        "session_keyframes",
        _session_id(),
        sa.Column("tick", sa.Integer, primary_key=True),
        sa.Column("log_index", sa.Integer, primary_key=True),
        sa.Column("blob", sa.LargeBinary, nullable=False),
    )
    op.create_table(
        "session_hashes",
        _session_id(),
        sa.Column("tick", sa.Integer, primary_key=True),
        sa.Column("log_index", sa.Integer, primary_key=True),
        sa.Column("state_hash", sa.String(64), nullable=False),
    )
    op.create_table(
        "session_users",
        _session_id(),
        sa.Column("user", sa.Integer, primary_key=True),
        sa.Column("name", sa.String(64), nullable=False),
        sa.Column("role", sa.String(16), nullable=False),
        sa.Column("person", sa.String(64)),
    )


def downgrade() -> None:
    for table in ("session_users", "session_hashes", "session_keyframes", "session_chunks"):
        op.drop_table(table)
    op.drop_index("sessions_by_room", "sessions")
    op.drop_table("sessions")
