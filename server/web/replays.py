"""A server's replay rooms: opened from a recorded session, joined with a pass, closed when no
one watches (issue 19 item 2; docs/decisions/replay-room.md).

A replay room (:class:`rooms.replay_room.ReplayRoom`) is held by the registry beside the live
rooms, so the socket, the runner and the figures take it as any room; it counts against the
server's rooms and node budget, not against its owner's open rooms (web.keeper), and it is
neither checkpointed nor recorded. Who may open one: the session's room's owner and the
operator (web.access.Access.may_manage). Opening answers a *pass*: a random token, kept hashed
for as long as the room lives, that joins it as instructor; the principal's own token does too.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from dataclasses import dataclass

from rooms import Admission, JoinError, RequestError, RoomConfig, RoomRegistry, RoomSource
from rooms.assessment import Assessor
from rooms.core import RoomCore
from rooms.recording import Recording
from rooms.replay_room import ReplayRoom
from rooms.replayer import Replayer
from store import DataDirectory
from store.tokens import new_token, token_hash

from .access import Access, Principal
from .room_bodies import BodyError, Spec, build_source
from .settings import Settings

log = logging.getLogger("softroom.replays")

#: A replay room's id: this and the session's id (both within SPEC §6.1's room id pattern).
ROOM_PREFIX = "replay-"


class ReplayError(Exception):
    """A replay the server cannot open: ``status`` (HTTP), ``code`` and ``message``."""

    def __init__(self, status: int, code: str, message: str) -> None:
        super().__init__(message)
        self.status, self.code, self.message = status, code, message


@dataclass(frozen=True)
class Session:
    """What a replay needs of a recorded session: its room's owner, body and settings (from
    the room's record, or the session's own when the room was deleted) and its recording."""

    id: str
    room_id: str
    owner_id: str
    spec: Spec
    options: dict
    recording: Recording
    engine: str = ""
    #: Its room is recording it now: it plays to its last chunk (and is not truncated).
    live: bool = False


@dataclass(frozen=True)
class Opened:
    """A replay room opened (or found open) for a caller, and the caller's pass to it."""

    room: ReplayRoom
    credentials: str
    reused: bool


def replay_room_id(session_id: str) -> str:
    return ROOM_PREFIX + session_id


def build_replayer(source: RoomSource, recording: Recording, config: RoomConfig) -> Replayer:
    """The replayer of a recording (on a thread: it restores the first keyframe), each core it
    builds assessed as the live one was, so its ``force_breach`` events replay
    (rooms.assessment)."""
    return Replayer(source, recording, config, on_core=_assess)


def _assess(core: RoomCore) -> None:
    core.assessor = Assessor(core)


class ReplayRooms:
    """The replay rooms of ``registry``; ``make_replayer(source, recording, config)`` builds
    each one's replayer (:func:`build_replayer`)."""

    def __init__(
        self, registry: RoomRegistry, access: Access, data: DataDirectory, settings: Settings,
        make_replayer: Callable[[RoomSource, Recording, RoomConfig], Replayer] = build_replayer,
    ) -> None:  # fmt: skip
        self.registry, self.access, self.data, self.settings = registry, access, data, settings
        self.make_replayer = make_replayer
        #: Passes by their hash: (the room, principal); a pass of a room closed since joins
        #: no later replay of the session.
        self.passes: dict[str, tuple[ReplayRoom, Principal]] = {}
        self._opening: dict[str, asyncio.Lock] = {}

    async def open(self, session: Session, principal: Principal) -> Opened:
        """The replay room of ``session`` (opened, or the one open) and a new pass for
        ``principal``. ReplayError: 403 not the caller's, 409 cannot be replayed (why), 503
        past the server's rooms or nodes."""
        if not self.access.may_manage(principal, session):
            raise ReplayError(403, "forbidden", f"session {session.id!r} is not yours")
        room_id = replay_room_id(session.id)
        lock = self._opening.setdefault(session.id, asyncio.Lock())
        async with lock:  # two callers at once open one room
            room = self.registry.get(room_id)
            if isinstance(room, ReplayRoom) and (room.abandoned or room.closed):
                await self.close(room_id)  # it lingered out: a new one takes its place
                room = None
            reused = isinstance(room, ReplayRoom)
            if room is not None and not reused:
                raise ReplayError(409, "exists", f"room {room_id!r} is a live room")
            if not reused:
                room = await self._start(session, room_id)
        assert isinstance(room, ReplayRoom)
        token = new_token()
        self.passes[token_hash(token)] = (room, principal)
        return Opened(room, token, reused)

    async def _start(self, session: Session, room_id: str) -> ReplayRoom:
        try:
            source = await build_source(session.spec, self.data, self.settings)
        except BodyError as error:
            raise ReplayError(409, "unavailable", f"the session's body: {error}") from None
        self._check_budget(source.model.node_count)
        config = self.settings.room_config(**session.options)
        try:
            replayer = await asyncio.to_thread(
                self.make_replayer, source, session.recording, config
            )
        except Exception as error:  # a keyframe that does not restore: say why
            raise ReplayError(409, "not_replayable", _not_replayable(session, error)) from None
        room = ReplayRoom(
            room_id, replayer, clock=self.registry.clock, session_id=session.id, live=session.live,
            linger_s=self.settings.replay_linger_s, max_lag_s=self.settings.replay_max_lag_s,
        )  # fmt: skip
        room.owner_id = session.owner_id
        room.on_abandoned = self._abandoned
        self._check_budget(source.model.node_count)  # again: rooms may have come meanwhile
        try:
            await self.registry.adopt(room)
        except RequestError as error:
            raise ReplayError(503, "too_many_rooms", error.message) from None
        log.info("replay %s of session %s opened at tick %d", room_id, session.id, room.tick)
        return room

    def _check_budget(self, nodes: int) -> None:
        held = sum(room.node_count for room in self.registry.rooms.values())
        budget = self.settings.max_server_nodes
        if held + nodes > budget:
            raise ReplayError(
                503, "too_many_nodes", f"this server's open rooms hold {held} nodes; a replay "
                f"of {nodes} more is past its budget (max_server_nodes {budget})",
            )  # fmt: skip

    def _abandoned(self, room: ReplayRoom) -> None:
        """No one watched ``room`` for ``replay_linger_s``: close it (from its loop, so on the
        event loop; the close waits for that loop to end, hence a task)."""
        log.info("replay %s closed: no one watched it for %gs", room.id, room.linger_s)
        asyncio.get_running_loop().create_task(self.close(room.id, room))

    async def close(self, room_id: str, which: ReplayRoom | None = None) -> bool:
        """Close replay room ``room_id`` (if ``which``, only if it is still that one: a new
        replay of the session may have taken its id); False if there is none."""
        room = self.registry.get(room_id)
        if not isinstance(room, ReplayRoom) or (which is not None and room is not which):
            return False
        self.passes = {k: v for k, v in self.passes.items() if v[0] is not room}
        await self.registry.close(room_id)
        lock = self._opening.get(room.session_id)
        if lock is not None and not lock.locked():  # else an open() holds it, to reopen
            del self._opening[room.session_id]
        return True

    # --- joins (web.access.Access.admitters; called on a thread) --------------------------------

    def admit(self, room_id: str, role: str, token: str) -> Admission | None:
        """Who joins replay room ``room_id`` with ``token``: a pass of it, or the principal
        token of one who may manage it, as instructor. None for a room that is no replay."""
        room = self.registry.get(room_id)
        if not isinstance(room, ReplayRoom):
            return None
        held = self.passes.get(token_hash(token or ""))
        principal = held[1] if held is not None and held[0] is room else None
        if principal is not None and self.access.revoked(principal.id):
            principal = None  # a pass is worth no more than the token it was opened with
        if principal is None:
            principal = self.access.principal(token)
            if principal is not None and not self.access.may_manage(principal, room):
                principal = None
        if principal is None:
            raise JoinError("unauthorised", "wrong credentials for this replay: open it with "
                            "POST /api/sessions/{session}/replay", "unauthorised")  # fmt: skip
        if role != "instructor":
            raise JoinError("unauthorised", "a replay is joined as instructor", "unauthorised")
        return Admission(principal.name, principal.id, "instructor")


def _not_replayable(session: Session, error: Exception) -> str:
    text = getattr(error, "message", None) or str(error) or type(error).__name__
    message = f"session {session.id!r} cannot be replayed: {text}"
    if session.engine:
        message += f" (recorded by engine {session.engine})"
    return message
