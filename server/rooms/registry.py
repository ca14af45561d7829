"""The rooms of one server process: create, find, list, close (docs/design.md §2: one process owns
its
rooms)."""

from __future__ import annotations

import re
import secrets
from collections.abc import Callable
from typing import Protocol

import tissue

from .config import RoomConfig
from .core import RoomCore
from .errors import RequestError
from .room import Room
from .sources import RoomSource

ROOM_ID = re.compile(r"[A-Za-z0-9_.-]{1,64}")  # SPEC §6.1 join.room


class RoomRunner(Protocol):
    """What runs a room's cycles (web.room_loop: an asyncio task and a worker thread)."""

    async def start(self, room: Room) -> None: ...

    async def stop(self, room: Room) -> None: ...


class RoomRegistry:
    """Rooms by id, at most ``max_rooms``, each run by ``runner`` on ``clock`` (s, monotonic)."""

    def __init__(self, runner: RoomRunner, clock: Callable[[], float], max_rooms: int = 16) -> None:
        self.runner = runner
        self.clock = clock
        self.max_rooms = max_rooms
        self.rooms: dict[str, Room] = {}

    async def create(self, source: RoomSource, config: RoomConfig | None = None, **room) -> Room:
        """A new, started room: :meth:`build` (``room``: its keywords) then :meth:`adopt`.
        RequestError ``bad_value`` for a taken or malformed id, ``room_full`` past
        ``max_rooms``."""
        return await self.adopt(self.build(source, config, **room))

    def build(
        self,
        source: RoomSource,
        config: RoomConfig | None = None,
        *,
        room_id: str | None = None,
        material: tissue.Material | None = None,
        core: RoomCore | None = None,
    ) -> Room:
        """A room not yet held or started: what :meth:`create` builds, callable on another
        thread (a large body takes seconds to build; the event loop must not wait for it)."""
        self._check(room_id)
        if room_id is None:
            room_id = secrets.token_hex(4)
            while room_id in self.rooms:
                room_id = secrets.token_hex(4)
        return Room(room_id, source, config, material=material, clock=self.clock, core=core)

    async def adopt(self, room: Room) -> Room:
        """Hold and start ``room`` (from :meth:`build`); the checks again, as another room may
        have come while it was built."""
        self._check(room.id)
        self.rooms[room.id] = room
        await self.runner.start(room)
        return room

    def _check(self, room_id: str | None) -> None:
        if len(self.rooms) >= self.max_rooms:
            raise RequestError("room_full", f"this server holds at most {self.max_rooms} rooms")
        if room_id is None:
            return
        if not ROOM_ID.fullmatch(room_id):
            raise RequestError("bad_value", f"room id: expected {ROOM_ID.pattern}, got {room_id!r}")
        if room_id in self.rooms:
            raise RequestError("bad_value", f"room {room_id!r} exists")

    def get(self, room_id: str) -> Room | None:
        return self.rooms.get(room_id)

    async def close(self, room_id: str, close: str = "room_closed") -> bool:
        room = self.rooms.pop(room_id, None)
        if room is None:
            return False
        room.dispose(close)
        await self.runner.stop(room)
        return True

    async def close_all(self, close: str = "server_shutdown") -> None:
        for room_id in list(self.rooms):
            await self.close(room_id, close)
