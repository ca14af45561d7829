"""Tissue checkpoints: a room core's full state (rooms.checkpoint's blobs), the newest few kept
per room (issue 18 item 2).

A checkpoint is one row written in one transaction, so a server killed while writing one
leaves the previous checkpoint whole (SQLite's journal); the blob's own checksum catches any
other damage when it is read back.
"""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import Connection, delete, insert, select

from .fencing import hold_fence
from .schema import checkpoints

#: Checkpoints kept per room: the newest, and older ones to fall back on if it is unreadable.
KEEP = 3


@dataclass(frozen=True)
class Checkpoint:
    room_id: str
    tick: int
    state_hash: str
    created_at: float
    blob: bytes


def save_checkpoint(
    connection: Connection, checkpoint: Checkpoint, keep: int = KEEP, fence: int | None = None
) -> None:
    """Store ``checkpoint`` (replacing one of the same tick) and drop all but the newest
    ``keep``. ``fence``: the room's lease's (store.fencing; FencedOut when it was taken over)."""
    hold_fence(connection, checkpoint.room_id, fence)
    table = checkpoints.c
    connection.execute(delete(checkpoints).where(
        (table.room_id == checkpoint.room_id) & (table.tick == checkpoint.tick)
    ))  # fmt: skip
    connection.execute(insert(checkpoints).values(
        room_id=checkpoint.room_id, tick=checkpoint.tick, state_hash=checkpoint.state_hash,
        created_at=checkpoint.created_at, blob=checkpoint.blob,
    ))  # fmt: skip
    kept = (
        select(table.tick).where(table.room_id == checkpoint.room_id)
        .order_by(table.tick.desc()).limit(keep)
    )  # fmt: skip
    connection.execute(delete(checkpoints).where(
        (table.room_id == checkpoint.room_id) & table.tick.not_in(kept.scalar_subquery())
    ))  # fmt: skip


def room_checkpoints(connection: Connection, room_id: str) -> list[Checkpoint]:
    """The room's checkpoints, newest first."""
    table = checkpoints.c
    query = select(checkpoints).where(table.room_id == room_id).order_by(table.tick.desc())
    return [
        Checkpoint(row.room_id, row.tick, row.state_hash, row.created_at, bytes(row.blob))
        for row in connection.execute(query)
    ]
