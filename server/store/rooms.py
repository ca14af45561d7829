"""Room records: what rebuilds a room after a restart (its body, material and settings, its
owner and state) and its members (issue 18 item 2).

Functions over a SQLAlchemy connection: the writer thread calls the writes, REST handlers and
the start-up the reads. Sources and options are JSON the web layer writes and reads; the store
does not interpret them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from sqlalchemy import Connection, delete, insert, select, update

from .fencing import hold_fence
from .schema import bodies, members, rooms

OPEN, CLOSED = "open", "closed"


@dataclass(frozen=True)
class RoomRecord:
    id: str
    owner_id: str
    state: str
    source: dict[str, Any]
    material: dict[str, Any] | None
    options: dict[str, Any]
    created_at: float
    opened_at: float
    closed_at: float | None = None


@dataclass(frozen=True)
class MemberRecord:
    room_id: str
    user: int
    name: str
    role: str
    person: str


def _record(row) -> RoomRecord:
    return RoomRecord(
        id=row.id, owner_id=row.owner_id, state=row.state, source=json.loads(row.source),
        material=None if row.material is None else json.loads(row.material),
        options=json.loads(row.options), created_at=row.created_at, opened_at=row.opened_at,
        closed_at=row.closed_at,
    )  # fmt: skip


def add_room(connection: Connection, record: RoomRecord, fence: int | None = None) -> None:
    """``fence``: the lease of the worker creating the room (store.fencing), recorded with it."""
    connection.execute(insert(rooms).values(
        id=record.id, owner_id=record.owner_id, state=record.state,
        source=json.dumps(record.source), options=json.dumps(record.options),
        material=None if record.material is None else json.dumps(record.material),
        created_at=record.created_at, opened_at=record.opened_at, closed_at=record.closed_at,
        fence=fence,
    ))  # fmt: skip


def get_room(connection: Connection, room_id: str) -> RoomRecord | None:
    row = connection.execute(select(rooms).where(rooms.c.id == room_id)).first()
    return None if row is None else _record(row)


def list_rooms(
    connection: Connection, *, owner_id: str | None = None, state: str | None = None
) -> list[RoomRecord]:
    query = select(rooms).order_by(rooms.c.created_at, rooms.c.id)
    if owner_id is not None:
        query = query.where(rooms.c.owner_id == owner_id)
    if state is not None:
        query = query.where(rooms.c.state == state)
    return [_record(row) for row in connection.execute(query)]


def set_room_state(
    connection: Connection, room_id: str, state: str, at: float, fence: int | None = None
) -> None:
    """``fence``: the lease of the worker closing or reopening it (store.fencing): a worker
    whose lease was taken over cannot close the room under its new owner."""
    hold_fence(connection, room_id, fence)
    values = {"state": state, "opened_at": at, "closed_at": None} if state == OPEN else {
        "state": state, "closed_at": at}  # fmt: skip
    connection.execute(update(rooms).where(rooms.c.id == room_id).values(**values))


def delete_room(connection: Connection, room_id: str) -> None:
    """The room and everything hanging on it (invitations, members, checkpoints: CASCADE)."""
    connection.execute(delete(rooms).where(rooms.c.id == room_id))


def add_body(connection: Connection, digest: str, filename: str, size: int, at: float) -> None:
    known = connection.execute(select(bodies.c.hash).where(bodies.c.hash == digest)).first()
    if known is None:
        connection.execute(insert(bodies).values(
            hash=digest, filename=filename[:255], size_bytes=size, created_at=at,
        ))  # fmt: skip


# --- members ------------------------------------------------------------------------------------


def replace_members(connection: Connection, room_id: str, rows: list[MemberRecord]) -> None:
    """The room's members are ``rows`` (written with its checkpoint, so the two agree)."""
    connection.execute(delete(members).where(members.c.room_id == room_id))
    if rows:
        connection.execute(insert(members), [
            {"room_id": row.room_id, "user": row.user, "name": row.name, "role": row.role,
             "person": row.person}
            for row in rows
        ])  # fmt: skip


def room_members(connection: Connection, room_id: str) -> list[MemberRecord]:
    query = select(members).where(members.c.room_id == room_id).order_by(members.c.user)
    rows = connection.execute(query)
    return [MemberRecord(**row._asdict()) for row in rows]
