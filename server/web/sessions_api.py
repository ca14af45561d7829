"""The REST routes of recorded sessions (issue 19; docs/decisions/recording.md).

* ``GET /api/rooms/{room}/sessions`` — the room's sessions, newest first (its owner's or the
  operator's; a deleted room's sessions still list, by the owner they were recorded with).
* ``GET /api/sessions/{session}`` — one session's metadata: room, started and ended, ticks,
  duration, complete, truncated (cut off by a server killed mid-session), live (its room is
  recording it now), its users and trainees.

Who may: as for rooms (web.access): the room's owner instructor and the operator; 401 without a
principal's token, 403 another's, 404 none. Errors are ``{"detail": {"code", "message"}}``.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request

from store import recordings as stored
from store.rooms import get_room

from .access import Access, Principal
from .access_api import caller, fail
from .keeper import RoomKeeper

router = APIRouter(prefix="/api", tags=["sessions"])


def _read(request: Request, read) -> Any:
    database = request.app.state.store.database
    with database.engine.connect() as connection:
        return read(connection)


def describe_session(
    record: stored.SessionRecord, users: list[stored.SessionUser], keeper: RoomKeeper
) -> dict[str, Any]:
    """A session as REST shows it."""
    physics_hz = float(keeper.settings.room_config(**_rates(record.options)).physics_hz)
    ticks = record.end_tick - record.start_tick
    live = keeper.sessions.session_id(record.room_id) == record.id
    return {
        "session": record.id, "room": record.room_id, "owner": record.owner_id,
        "started_at": record.started_at, "ended_at": record.ended_at,
        "start_tick": record.start_tick, "end_tick": record.end_tick, "ticks": ticks,
        "physics_hz": physics_hz, "duration_s": ticks / physics_hz,
        "complete": record.complete, "live": live,
        "truncated": not record.complete and not live, "engine": record.engine,
        "assessed": record.assessment is not None, "source": record.source,
        "users": [_user(u) for u in users],
        "trainees": [_user(u) for u in users if u.role == "trainee"],
    }  # fmt: skip


def _rates(options: dict[str, Any]) -> dict[str, Any]:
    return {k: options[k] for k in ("physics_hz", "send_hz") if k in options}


def _user(user: stored.SessionUser) -> dict[str, Any]:
    return {"user": user.user, "name": user.name, "role": user.role, "person": user.person}


async def session_of(
    session_id: str, request: Request, principal: Annotated[Principal, Depends(caller)]
) -> stored.SessionRecord:
    """The session ``session_id`` if the caller may see it (its room's owner, the operator)."""
    record = await asyncio.to_thread(_read, request, lambda c: stored.get_session(c, session_id))
    if record is None:
        raise fail(404, "no_such_session", f"no session {session_id!r}")
    if not Access.may_manage(principal, record):
        raise fail(403, "forbidden", f"session {session_id!r} is not of your room")
    return record


@router.get("/rooms/{room_id}/sessions", summary="a room's recorded sessions, newest first")
async def get_room_sessions(
    room_id: str, request: Request, principal: Annotated[Principal, Depends(caller)]
) -> list[dict]:
    def read(connection):
        room = get_room(connection, room_id)
        sessions = stored.list_sessions(connection, room_id)
        users = {s.id: stored.list_session_users(connection, s.id) for s in sessions}
        return room, sessions, users

    room, sessions, users = await asyncio.to_thread(_read, request, read)
    owner = room if room is not None else (sessions[0] if sessions else None)
    if owner is None:
        raise fail(404, "no_such_room", f"no room {room_id!r}")
    if not Access.may_manage(principal, owner):
        raise fail(403, "forbidden", f"room {room_id!r} is not yours")
    keeper: RoomKeeper = request.app.state.keeper
    return [
        describe_session(s, users[s.id], keeper)
        for s in sessions
        if Access.may_manage(principal, s)  # an id used again by another owner: theirs only
    ]


@router.get("/sessions/{session_id}", summary="one recorded session")
async def get_session(
    request: Request, record: Annotated[stored.SessionRecord, Depends(session_of)]
) -> dict:
    users = await asyncio.to_thread(
        _read, request, lambda c: stored.list_session_users(c, record.id)
    )
    return describe_session(record, users, request.app.state.keeper)
