"""Keeps a server's rooms in its store: a new room is recorded, a running room checkpointed,
every open room restored at start, an idle room closed and a closed one reopened (issue 18;
docs/decisions/durable-rooms.md).

A running room is checkpointed at its cycle boundaries (web.checkpointing) and its session
recorded the same way (web.recordings, issue 19): it starts at the room's first boundary and
ends, with its assessment, when the room closes or the server stops; neither the loop nor the
physics waits for a disk.
"""

from __future__ import annotations

import asyncio
import logging
import secrets
import time
from collections.abc import Awaitable, Callable
from typing import TYPE_CHECKING

import wire
from rooms import RequestError, Room, RoomRegistry
from rooms import checkpoint as checkpoints
from rooms.materials import material_from_wire, material_to_wire
from rooms.members import Member
from rooms.replay_room import ReplayRoom
from store import Database, DataDirectory, access
from store import checkpoints as stored
from store import rooms as records
from store.writer import Wait, Writer

from .checkpointing import Checkpointer, settled
from .node_budget import NodeBudget
from .recordings import RECORD_BYTES, SessionRecorders
from .room_bodies import BodyError, Spec, build_source
from .settings import Settings

if TYPE_CHECKING:
    from .workers import Worker

log = logging.getLogger("softroom.keeper")


class KeeperError(Exception):
    """A room request the keeper refuses: ``status`` (HTTP), ``code`` and ``message``."""

    def __init__(self, status: int, code: str, message: str) -> None:
        super().__init__(message)
        self.status, self.code, self.message = status, code, message


class LeaseLost(Exception):  # noqa: N818 (what happened)
    """The room's lease ran out here while it was being opened (web.workers' local deadline):
    it is stopped again, and its takeover left to the next heartbeat."""


class RoomKeeper:
    """The registry's rooms, kept in ``database`` through ``writer``; ``wall`` is the clock of
    the records (s since the epoch), the registry's the clock of the rooms."""

    def __init__(
        self,
        registry: RoomRegistry,
        database: Database,
        writer: Writer,
        data: DataDirectory,
        settings: Settings,
        wall: Callable[[], float] = time.time,
    ) -> None:
        self.registry, self.database, self.writer = registry, database, writer
        self.data, self.settings, self.wall = data, settings, wall
        self.checkpointer = Checkpointer(writer, settings, wall, self._fence)
        #: Rooms that are recorded open but could not be restored, with why (REST shows it).
        self.unavailable: dict[str, str] = {}
        self._empty_since: dict[str, float] = {}
        self.sessions = SessionRecorders(writer, settings, wall)
        #: The leases of this worker's rooms when it is one of several (web.workers.Worker);
        #: None for one process alone.
        self.leases: Worker | None = None
        #: Nodes held by the bodies being built, beside the open rooms' (web.node_budget).
        self.builds = NodeBudget(settings.max_server_nodes, self.held_nodes)

    def lease_from(self, worker: Worker) -> None:
        """Serve the rooms under ``worker``'s leases: their writes carry their lease's fence, and
        a write fenced out (another worker took the room over) stops the room as a lost
        renewal does (web.workers)."""
        self.leases = worker
        self.sessions.fence = worker.fence
        self.checkpointer.on_fenced_out = worker.write_fenced_out
        self.sessions.on_fenced_out = worker.write_fenced_out

    def _fence(self, room_id: str) -> int | None:
        return None if self.leases is None else self.leases.fence(room_id)

    # --- reads (callers in a thread when on the event loop) -------------------------------------

    def record(self, room_id: str) -> records.RoomRecord | None:
        with self.database.engine.connect() as connection:
            return records.get_room(connection, room_id)

    def list_records(self, owner_id: str | None = None) -> list[records.RoomRecord]:
        with self.database.engine.connect() as connection:
            return records.list_rooms(connection, owner_id=owner_id)

    def record_body(self, digest: str, filename: str, size: int) -> None:
        """Record an uploaded file kept in the data directory (from a thread: it waits)."""
        at = self.wall()
        self.writer.submit(lambda c: records.add_body(c, digest, filename, size, at)).result()

    async def _write(self, write) -> object:
        return await asyncio.wrap_future(self.writer.submit(write))

    # --- create, open, close --------------------------------------------------------------------

    def _check_limits(self, owner_id: str, owner_is_operator: bool) -> None:
        open_rooms = len(self.registry.rooms)
        if open_rooms >= self.registry.max_rooms:
            raise KeeperError(
                409, "too_many_rooms", f"this server has {open_rooms} rooms open, its limit "
                "(max_rooms): close one first",
            )  # fmt: skip
        limit = self.settings.max_open_rooms_per_instructor
        owned = sum(1 for room in self.registry.rooms.values()
                    if room.owner_id == owner_id and not isinstance(room, ReplayRoom))  # fmt: skip
        if not owner_is_operator and owned >= limit:
            raise KeeperError(
                409, "too_many_rooms", f"you have {owned} rooms open, the limit per instructor "
                "(max_open_rooms_per_instructor): close one first",
            )  # fmt: skip

    async def create(
        self,
        spec: Spec,
        source,
        options: dict,
        material,
        owner_id: str,
        *,
        owner_is_operator: bool = False,
        room_id: str | None = None,
    ) -> Room:
        """A new room on ``source`` (rebuilt from ``spec`` after a restart), recorded as open.

        KeeperError ``too_many_rooms`` past a limit, ``exists`` for a taken id; RequestError
        ``bad_value`` for a malformed id (the registry's)."""
        self._check_limits(owner_id, owner_is_operator)
        if room_id is not None and await asyncio.to_thread(self.record, room_id) is not None:
            raise KeeperError(409, "exists", f"room {room_id!r} exists")
        if self.leases is not None:  # its lease before its record: see web.takeover
            room_id = room_id or secrets.token_hex(4)
            await self.leases.claim(room_id)
        try:
            return await self._create(spec, source, options, material, owner_id, room_id)
        except BaseException:
            await self._release(room_id)
            raise

    async def _create(self, spec: Spec, source, options: dict, material, owner_id: str,
                      room_id: str | None) -> Room:  # fmt: skip
        config = self.settings.room_config(**options)
        material_wire = None if material is None else wire.object_to_dict(
            material_to_wire(material), "material")  # fmt: skip
        session = {"source": spec, "material": material_wire, "options": options}
        room = await self._start(
            source, config, owner_id, session, room_id=room_id, material=material
        )
        now = self.wall()
        record = records.RoomRecord(
            id=room.id, owner_id=owner_id, state=records.OPEN, source=spec,
            material=material_wire, options=options, created_at=now, opened_at=now,
        )  # fmt: skip
        try:
            await self._write(lambda connection: records.add_room(connection, record))
        except Exception as error:
            await self.registry.close(room.id)
            await self.end_session(room)
            message = f"the room could not be saved: {error}"
            raise KeeperError(503, "not_saved", message) from None
        self.checkpointer.start(room.id)
        return room

    async def restore_all(self) -> list[Room]:
        """Every room recorded open, from its newest readable checkpoint; a room that cannot be
        restored stays recorded (and listed as unavailable, with why), the others open."""
        opened = []
        open_records = await asyncio.to_thread(
            lambda: [r for r in self.list_records() if r.state == records.OPEN]
        )
        for record in open_records:
            try:
                opened.append(await self.open(record))
            except (BodyError, KeeperError, RequestError) as error:
                reason = getattr(error, "message", None) or str(error)
                self.unavailable[record.id] = reason
                log.error("room %s cannot be restored: %s", record.id, reason)
        return opened

    async def open(self, record: records.RoomRecord) -> Room:
        """The room of ``record`` running again, at its newest readable checkpoint (or at rest
        when it has none); BodyError when its body cannot be rebuilt."""
        source = await build_source(record.source, self.data, self.settings)
        config = self.settings.room_config(**record.options)
        material = None if record.material is None else material_from_wire(
            wire.object_from_dict("material", record.material))  # fmt: skip
        saved = await asyncio.to_thread(self._checkpoints, record.id)
        core, members = None, []
        for checkpoint in saved:
            try:
                snapshot = await asyncio.to_thread(checkpoints.decode, checkpoint.blob)
                core = await asyncio.to_thread(checkpoints.restore, source, config, snapshot)
            except checkpoints.CheckpointError as error:
                log.warning("room %s: checkpoint at tick %d unusable (%s); trying an older one",
                            record.id, checkpoint.tick, error.message)  # fmt: skip
                continue
            members = await asyncio.to_thread(self._members, record.id)
            break
        if saved and core is None:
            log.error("room %s: no checkpoint could be read; it starts at rest", record.id)
        session = {"source": record.source, "material": record.material, "options": record.options}
        room = await self._start(
            source, config, record.owner_id, session, room_id=record.id, material=material,
            core=core, members=members,
        )  # fmt: skip
        self.checkpointer.start(room.id, at=room.clock())
        self.unavailable.pop(record.id, None)
        return room

    async def _start(
        self, source, config, owner_id: str, session: dict, members=(), **room
    ) -> Room:
        """The room built on a thread (a large body's build must not stall the other rooms,
        issue 16), its restored ``members`` back and its session recording (``session``: the
        record's source, material and options), then held and started by the registry."""
        self._check_budget(source)
        built = await asyncio.to_thread(self.registry.build, source, config, **room)
        built.owner_id = owner_id
        self._restore_members(built, list(members))
        first = await asyncio.to_thread(checkpoints.prepare, built.core)  # seconds on a 64³
        self._check_budget(source)  # again: rooms may have come while it was built
        self.sessions.start(built, **session, first=first)  # before its loop: the whole session
        try:
            adopted = await self.registry.adopt(built)
        except BaseException:
            await self.end_session(built)
            raise
        if self.leases is not None and self.leases.fence(adopted.id) is None:
            await self.drop(adopted.id)  # its lease's deadline passed while it was built
            raise LeaseLost(f"room {adopted.id!r} lost its lease while it was opened")
        return adopted

    def held_nodes(self) -> int:
        return sum(room.node_count for room in self.registry.rooms.values())

    def _check_budget(self, source) -> None:
        held = self.held_nodes()
        nodes, budget = source.model.node_count, self.settings.max_server_nodes
        if held + nodes > budget:
            raise KeeperError(
                503, "too_many_nodes", f"this server's open rooms hold {held} nodes; a body of "
                f"{nodes} more is past its budget (max_server_nodes {budget}): close a room first",
            )  # fmt: skip

    def _owner_kind(self, owner_id: str) -> str | None:
        with self.database.engine.connect() as connection:
            principal = access.get_principal(connection, owner_id)
        return None if principal is None else principal.kind

    def _checkpoints(self, room_id: str) -> list[stored.Checkpoint]:
        with self.database.engine.connect() as connection:
            return stored.room_checkpoints(connection, room_id)

    def _members(self, room_id: str) -> list[records.MemberRecord]:
        with self.database.engine.connect() as connection:
            return records.room_members(connection, room_id)

    def _restore_members(self, room: Room, members: list[records.MemberRecord]) -> None:
        now = room.clock()
        users = room.core.users
        for record in members:
            if record.user not in users:
                continue
            member = Member(record.user, record.name, record.role, None, dropped_at=now,
                            grace_s=self.settings.restart_grace_s,
                            person=record.person)  # fmt: skip
            room.users[member.user] = member
        room.settle_restored_members()

    async def close(self, room_id: str, close: str = "room_closed") -> bool:
        """Checkpoint the room, record it closed and stop it; False if it is not open."""
        room = self.registry.get(room_id)
        if room is None:
            return False
        await self.registry.close(room_id, close)
        await self.checkpoint(room, force=True)
        await self.end_session(room)
        closed_at, waits = self.wall(), Wait(RECORD_BYTES)
        closing = lambda c: records.set_room_state(c, room_id, records.CLOSED, closed_at)  # noqa: E731
        await self._settled(self.writer.submit(closing, waits))
        self.checkpointer.forget(room_id)
        self._empty_since.pop(room_id, None)
        await self._release(room_id)
        return True

    async def drop(self, room_id: str) -> None:
        """Stop a room whose lease was lost, at once and without a checkpoint (its new owner's
        state must not be overwritten); its clients are closed with 4010 and reconnect."""
        room = self.registry.get(room_id)
        await self.registry.close(room_id, "server_shutdown")
        if room is not None:
            await self.end_session(room)
        self.checkpointer.forget(room_id)
        self._empty_since.pop(room_id, None)

    async def _release(self, room_id: str | None) -> None:
        if self.leases is not None and room_id is not None:
            await self.leases.release(room_id)

    async def reopen(self, room_id: str) -> Room:
        """A closed room running again at its last checkpoint."""
        record = await asyncio.to_thread(self.record, room_id)
        if record is None:
            raise KeeperError(404, "no_such_room", f"no room {room_id!r}")
        running = self.registry.get(room_id)
        if running is not None:
            return running
        owner = await asyncio.to_thread(self._owner_kind, record.owner_id)
        self._check_limits(record.owner_id, owner_is_operator=owner == access.OPERATOR)
        if self.leases is not None:
            await self.leases.claim(room_id)
        try:
            room = await self.open(record)
        except BaseException:
            await self._release(room_id)
            raise
        await self._write(lambda c: records.set_room_state(c, room_id, records.OPEN, self.wall()))
        return room

    async def delete(self, room_id: str) -> bool:
        """The room closed and gone from the store, with its checkpoints and invitations."""
        if await asyncio.to_thread(self.record, room_id) is None:
            return False
        room = self.registry.get(room_id)
        await self.registry.close(room_id)
        if room is not None:
            await self.end_session(room)
        await self._write(lambda connection: records.delete_room(connection, room_id))
        self.checkpointer.forget(room_id)
        self.unavailable.pop(room_id, None)
        await self._release(room_id)
        return True

    async def shutdown(self) -> None:
        """Every room checkpointed and stopped (recorded open: it comes back at the next start)."""
        for room_id in list(self.registry.rooms):
            room = self.registry.get(room_id)
            await self.registry.close(room_id, "server_shutdown")
            if room is not None and not isinstance(room, ReplayRoom):
                await self.checkpoint(room, force=True)
                await self.end_session(room)
        await asyncio.to_thread(self.writer.flush)

    async def end_session(self, room: Room) -> None:
        """End ``room``'s recorded session (its loop stopped) and wait for the write."""
        ended = None
        if self.sessions.session_id(room.id) is not None:  # its last mark, captured off the loop
            ended = await asyncio.to_thread(checkpoints.capture, room.core)
        written = self.sessions.finish(room, ended)
        if written is None:
            return
        try:
            await self._settled(written)
        except Exception as error:  # logged by web.recordings; the room still closes
            log.debug("room %s: its session's end not saved: %s", room.id, error)

    async def _settled(self, written) -> object:
        return await settled(self.writer, written, self.settings.store_retry_s)

    # --- the boundary: checkpoints, recordings, presence ---------------------------------------

    def on_boundary(self, room: Room) -> Awaitable[None] | None:
        """A cycle boundary of ``room`` (web.room_loop): its checkpoint and its session's chunk
        when one is due; the idle-close clock. A replay room is neither checkpointed nor
        recorded (docs/decisions/replay-room.md).

        A capture of a body of ``capture_thread_min_nodes`` or more is copied on a thread: then
        what is returned is for the room's loop to await before its next cycle, so nothing steps
        the core meanwhile and the event loop goes on (docs/performance/abuse.md, session 32)."""
        if isinstance(room, ReplayRoom):
            return None
        now = room.clock()
        self._note_presence(room, now)
        room.not_saved = self.not_saved(room.id)
        # Most boundaries have nothing due: two questions, not the full calls below (the same
        # answers: each of those would return at its first test).
        if self.checkpointer.quiet(room.id, now) and self.sessions.quiet(room.id):
            return None
        checkpoint = self.checkpointer.due(room, now, self.sessions.applied(room.id))
        if not checkpoint and not self.sessions.capture_due(room.id):
            self.sessions.boundary(room)
            return None
        if room.node_count < self.settings.capture_thread_min_nodes:
            self._captured(room, checkpoints.capture(room.core), checkpoint)
            return None
        return self._capture_off_loop(room, checkpoint)

    async def _capture_off_loop(self, room: Room, checkpoint: bool) -> None:
        """The boundary's capture, its arrays copied on a thread; the header after, on the loop:
        a join while the room waits (Room.join applies at once) changes the header, not the
        arrays, so the two are of one state (rooms.checkpoint.capture_arrays)."""
        try:
            arrays = await asyncio.to_thread(checkpoints.capture_arrays, room.core)
            snapshot = checkpoints.CoreSnapshot(checkpoints.capture_header(room.core), arrays)
            self._captured(room, snapshot, checkpoint)
        except Exception as error:  # a failing capture must not stop the room
            log.error("room %s: boundary capture failed: %s", room.id, error)

    def _captured(self, room: Room, snapshot: checkpoints.CoreSnapshot, checkpoint: bool) -> None:
        if checkpoint:
            self.checkpointer.write(room, snapshot, self.sessions.applied(room.id))
        self.sessions.boundary(room, snapshot)  # a keyframe or a mark due takes this capture

    async def checkpoint(self, room: Room, *, force: bool = False) -> None:
        """Checkpoint ``room`` now (its loop stopped, or at a boundary) and wait for the write."""
        await self.checkpointer.checkpoint(room, force=force)

    def not_saved(self, room_id: str) -> bool:
        """Whether the room's last checkpoint failed (a full disk; past the outage's bound) or
        its recording did or has a gap: REST and figures say so (rooms.Room.not_saved)."""
        return self.checkpointer.failed(room_id) or self.sessions.not_saved(room_id)

    # --- idle close -----------------------------------------------------------------------------

    def _note_presence(self, room: Room, now: float) -> None:
        for member in room.users.values():  # a loop, not any(): once a cycle
            if member.client is not None:
                if self._empty_since:
                    self._empty_since.pop(room.id, None)
                return
        self._empty_since.setdefault(room.id, now)

    def idle_rooms(self, now: float) -> list[str]:
        """Rooms with no client connected for ``room_idle_close_s``."""
        limit = self.settings.room_idle_close_s
        return [
            room_id for room_id, since in self._empty_since.items()
            if now - since >= limit and room_id in self.registry.rooms
        ]  # fmt: skip

    async def close_idle(self) -> list[str]:
        closed = []
        for room_id in self.idle_rooms(self.registry.clock()):
            if await self.close(room_id, "room_closed"):
                log.info("room %s closed: no one connected for %gs", room_id,
                         self.settings.room_idle_close_s)  # fmt: skip
                closed.append(room_id)
        return closed
