"""Fencing tokens on a room's writes (issue 21; docs/decisions/room-directory.md).

A room leased from the directory (package ``directory``) is written with its lease's fence;
the room's record keeps the newest fence a write carried (``rooms.fence``), and a write whose
fence is older is refused with :class:`FencedOut` in its own transaction. So a worker that
stalled past its lease and wakes after another claimed the room cannot overwrite the new
owner's checkpoints or recordings. A write without a fence (one server, no directory) is never
checked.
"""

from __future__ import annotations

from sqlalchemy import Connection, or_, select, update

from .schema import rooms


class FencedOut(Exception):  # noqa: N818 (the name the interface gives)
    """A write carried an older fence than the room's: its lease was taken over."""

    def __init__(self, room_id: str, fence: int, current: int) -> None:
        super().__init__(
            f"room {room_id}: a write with fence {fence} refused, the room is leased with "
            f"fence {current} now"
        )
        self.room_id, self.fence, self.current = room_id, fence, current


def hold_fence(connection: Connection, room_id: str, fence: int | None) -> None:
    """Admit a write of ``room_id`` carrying ``fence`` in this transaction, recording the fence
    when it is the newest, or raise :class:`FencedOut`. ``None``: an unleased write, admitted.

    The update comes first: it takes the row's lock (PostgreSQL) or the database's write lock
    (SQLite) before the fence is read, so a claim recording a newer fence cannot slip between
    the check and the write."""
    if fence is None:
        return
    table = rooms.c
    connection.execute(
        update(rooms)
        .where((table.id == room_id) & or_(table.fence.is_(None), table.fence <= fence))
        .values(fence=fence)
    )
    current = connection.execute(select(table.fence).where(table.id == room_id)).scalar()
    if current is not None and current > fence:
        raise FencedOut(room_id, fence, current)


def set_fence(connection: Connection, room_id: str, fence: int) -> None:
    """A claim's new ``fence`` becomes the room's, before the claimant restores the room; from
    then on writes of older leases are refused (FencedOut if an even newer one is recorded)."""
    hold_fence(connection, room_id, fence)


def room_fence(connection: Connection, room_id: str) -> int | None:
    """The newest fence recorded for ``room_id`` (None: never leased, or no such room)."""
    return connection.execute(select(rooms.c.fence).where(rooms.c.id == room_id)).scalar()
