"""The REST route that opens a recorded session as a replay room (issue 19 item 2;
docs/decisions/replay-room.md).

* ``POST /api/sessions/{session}/replay`` — open the session's replay room, or reuse the one
  open, and answer its room id and a pass that joins it as instructor (``join`` with
  ``room``, ``role`` "instructor", ``credentials`` the pass; SPEC §6.1). Who may: as for
  sessions (web.sessions_api), the session's room's owner and the operator; the room itself
  may have been deleted since (a session outlives it, with its body and settings). A session
  still recording (``live``) replays up to its last chunk.

Errors are ``{"detail": {"code", "message"}}``: 401 no or unknown token, 403 not yours, 404 no
such session, 409 ``unavailable`` (its body cannot be rebuilt), ``not_replayable`` (its first
keyframe does not restore, or its recording cannot be read: why, and the engine that recorded
it), ``exists`` (a live room holds the replay's id), 503 ``too_many_rooms`` or
``too_many_nodes``.
"""

from __future__ import annotations

import asyncio
from typing import Annotated

from fastapi import APIRouter, Depends, Request
from pydantic import BaseModel, Field

import wire
from store import recordings as stored

from .access import Principal
from .access_api import caller, fail
from .keeper import RoomKeeper
from .recordings import engine_version, load_recording
from .replays import ReplayError, ReplayRooms, Session
from .sessions_api import session_of

router = APIRouter(prefix="/api", tags=["replay"])


class ReplayOpened(BaseModel):
    room: str = Field(description="the replay room's id, to join")
    session: str
    role: str = Field("instructor", description="the role to join it as")
    credentials: str = Field(description="the pass that joins it (valid while it is open)")
    websocket: str = Field("/ws", description="path of the WebSocket endpoint")
    protocol: int = Field(description="the protocol version the server speaks")
    reused: bool = Field(description="the replay room was open already (its playback shared)")
    start_tick: int
    end_tick: int
    physics_hz: float
    duration_s: float
    complete: bool = Field(description="the session ended cleanly")
    live: bool = Field(description="its room is recording it now: it plays to its last chunk")
    truncated: bool = Field(description="it was cut off: it plays to its last whole chunk")
    engine: str = Field(description="what recorded it")
    warning: str | None = Field(
        None, description="why its recorded hashes may not match (another engine version)"
    )


def replays_of(request: Request) -> ReplayRooms:
    return request.app.state.replays


def _load(request: Request, record: stored.SessionRecord) -> Session | None:
    """The session and its recording, from the store (on a thread)."""
    with request.app.state.store.database.engine.connect() as connection:
        loaded = load_recording(connection, record.id)
    if loaded is None:
        return None
    record, recording = loaded
    keeper: RoomKeeper = request.app.state.keeper
    return Session(
        id=record.id, room_id=record.room_id, owner_id=record.owner_id, spec=record.source,
        options=record.options, recording=recording, engine=record.engine,
        live=keeper.sessions.session_id(record.room_id) == record.id,
    )  # fmt: skip


@router.post("/sessions/{session_id}/replay", summary="open a recorded session as a replay room")
async def open_replay(
    request: Request,
    record: Annotated[stored.SessionRecord, Depends(session_of)],
    principal: Annotated[Principal, Depends(caller)],
) -> ReplayOpened:
    try:
        session = await asyncio.to_thread(_load, request, record)
    except ValueError as error:  # a damaged recording, or one with no first keyframe
        raise fail(409, "not_replayable", f"session {record.id!r}: {error}") from None
    if session is None:  # deleted meanwhile
        raise fail(404, "no_such_session", f"no session {record.id!r}")
    try:
        opened = await replays_of(request).open(session, principal)
    except ReplayError as error:
        raise fail(error.status, error.code, error.message) from None
    room, playback = opened.room, opened.room.playback
    here = engine_version()
    warning = None
    if session.engine and session.engine != here:
        warning = (f"recorded by {session.engine}; this server is {here}: the replay checks "
                   "every recorded hash and says where the first one does not match")  # fmt: skip
    hz = room.config.physics_hz
    return ReplayOpened(
        room=room.id, session=session.id, role="instructor", credentials=opened.credentials,
        websocket="/ws", protocol=max(wire.SUPPORTED_VERSIONS), reused=opened.reused,
        start_tick=playback.start_tick, end_tick=playback.end_tick, physics_hz=hz,
        duration_s=(playback.end_tick - playback.start_tick) / hz,
        complete=session.recording.complete, live=session.live, truncated=room.truncated,
        engine=session.engine, warning=warning,
    )  # fmt: skip
