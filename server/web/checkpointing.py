"""A running room's checkpoints (issue 18; docs/decisions/durable-rooms.md), for web.keeper.

The checkpoint is taken at a cycle boundary, while the physics thread is not running
(``rooms.checkpoint.capture``: copies; a large room's on a thread, its loop waiting: web.keeper),
and encoded and written on the store's writer thread, so neither the loop nor the physics waits
for a disk. A room that did not
change since its last checkpoint is not written again. Through a database outage a room's
newest checkpoint waits in memory, bounded; past the bound the room says it is not saved
(docs/decisions/store-outage.md).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

from rooms import Room
from rooms import checkpoint as checkpoints
from rooms.checkpoint import CoreSnapshot
from store import checkpoints as stored
from store import rooms as records
from store.fencing import FencedOut
from store.writer import Wait, Writer

from .recordings import snapshot_bytes
from .settings import Settings

log = logging.getLogger("softroom.keeper")


@dataclass
class _Kept:
    """What was last checkpointed of a room, to skip checkpoints of a room that did not change."""

    state_hash: str = ""
    members: tuple = ()
    at: float = -1e30
    failed: bool = False
    #: (tick, inputs applied, frozen) of the state last written or found unchanged (None: not
    #: known).
    place: tuple | None = None


async def settled(writer: Writer, written: Future, retry_s: float) -> object:
    """``written``'s result, or None once the database is away (it waits in memory), looked
    at every ``retry_s``."""
    waiting = asyncio.wrap_future(written)
    while True:
        done, _ = await asyncio.wait([waiting], timeout=retry_s)
        if done:
            return waiting.result()
        if writer.down is not None:
            return None


class Checkpointer:
    """The checkpoints of the rooms a keeper keeps, written through ``writer``; ``wall`` is the
    clock of the records (s since the epoch), ``fence`` a room's lease's fence for its writes
    (store.fencing; None unleased)."""

    def __init__(
        self,
        writer: Writer,
        settings: Settings,
        wall: Callable[[], float],
        fence: Callable[[str], int | None] = lambda room_id: None,
    ) -> None:
        self.writer, self.settings, self.wall, self.fence = writer, settings, wall, fence
        self._kept: dict[str, _Kept] = {}
        #: Called from the writer's thread with a room and the fence of its write that was
        #: fenced out (store.fencing): another worker took the room over (web.workers).
        self.on_fenced_out: Callable[[str, int], None] = lambda room_id, fence: None

    def start(self, room_id: str, at: float = -1e30) -> None:
        """Keep ``room_id`` from now on, its last checkpoint taken at ``at`` (room clock)."""
        self._kept[room_id] = _Kept(at=at)

    def forget(self, room_id: str) -> None:
        self._kept.pop(room_id, None)

    def boundary(self, room: Room, now: float, applied: int | None = None) -> CoreSnapshot | None:
        """A cycle boundary of ``room`` at ``now`` (its clock): a checkpoint when one is due,
        captured now and written when the room changed since the last. The capture, if any.
        ``applied``: as :meth:`due`'s."""
        if not self.due(room, now, applied):
            return None
        snapshot = checkpoints.capture(room.core)
        self.write(room, snapshot, applied)
        return snapshot

    def quiet(self, room_id: str, now: float) -> bool:
        """Whether :meth:`due` would say no at ``now`` without a look at the room: its interval
        has not run out (what the keeper's cycle asks first: web.keeper)."""
        kept = self._kept.get(room_id)
        return kept is not None and now - kept.at < self.settings.checkpoint_interval_s

    def due(self, room: Room, now: float, applied: int | None = None) -> bool:
        """Whether a checkpoint of ``room`` is due at ``now`` (its clock), a capture then to be
        passed to :meth:`write`; the interval starts again either way.

        ``applied``: the inputs its core applied (web.recordings). With these and its tick the
        same as at the last write (and its frozen flag: rooms.failures freezes a room without
        an input) and the same members, the state is too, and none is due (a 64³ room's
        capture and hash are its largest steady cost: docs/performance/abuse.md)."""
        kept = self._kept.setdefault(room.id, _Kept())
        if now - kept.at < self.settings.checkpoint_interval_s:
            return False
        kept.at = now
        place = _place(room, applied)
        return place is None or (place, _signature(room)) != (kept.place, kept.members)

    def write(self, room: Room, snapshot: CoreSnapshot, applied: int | None = None) -> Future:
        """Write ``snapshot``, ``room``'s capture at this boundary (:meth:`due`), on the
        writer's thread unless neither its state nor its members changed since the last."""
        kept = self._kept.setdefault(room.id, _Kept())
        return self._submit(room, kept, snapshot=snapshot, place=_place(room, applied))

    def _submit(
        self, room: Room, kept: _Kept, force: bool = False, snapshot: CoreSnapshot | None = None,
        place: tuple | None = None,
    ) -> Future:  # fmt: skip
        """Capture ``room`` now (or take ``snapshot``, captured now, at ``place``); on the
        writer's thread, hash it and write it unless neither its state nor its members changed
        since the last (``force``: write it anyway)."""
        snapshot = snapshot if snapshot is not None else checkpoints.capture(room.core)
        members = _signature(room)
        rows = [
            records.MemberRecord(room.id, m.user, m.name, m.role, m.person)
            for m in room.users.values()
        ]
        room_id, at, fence = room.id, self.wall(), self.fence(room.id)

        def write(connection) -> bool:
            state_hash = snapshot.state_hash
            if not force and (state_hash, members) == (kept.state_hash, kept.members):
                kept.place = place
                return False
            blob = checkpoints.encode(snapshot)
            stored.save_checkpoint(connection, stored.Checkpoint(
                room_id, snapshot.tick, state_hash, at, blob), fence=fence)  # fmt: skip
            records.replace_members(connection, room_id, rows)
            kept.state_hash, kept.members, kept.place = state_hash, members, place
            return True

        waits = Wait(snapshot_bytes(snapshot), key=("checkpoint", room_id))
        future = self.writer.submit(write, waits)

        def done(result: Future) -> None:
            error = result.exception()
            if isinstance(error, FencedOut):  # not a failure to save: the room is not ours
                self.on_fenced_out(room_id, error.fence)
                return
            if error is not None and not kept.failed:
                log.error("room %s: checkpoint not saved: %s", room_id, error)
            elif error is None and kept.failed:
                log.warning("room %s: checkpointed again", room_id)
            kept.failed = error is not None

        future.add_done_callback(done)
        return future

    async def checkpoint(self, room: Room, *, force: bool = False) -> None:
        """Checkpoint ``room`` now, its loop stopped (captured on a thread: nothing steps it),
        and wait for the write."""
        kept = self._kept.setdefault(room.id, _Kept())
        snapshot = await asyncio.to_thread(checkpoints.capture, room.core)
        future = self._submit(room, kept, force=force, snapshot=snapshot)
        try:
            await settled(self.writer, future, self.settings.store_retry_s)
        except Exception as error:  # logged by done(); the room's state stays in memory
            log.debug("room %s: checkpoint failed: %s", room.id, error)

    def failed(self, room_id: str) -> bool:
        """Whether the room's last checkpoint failed (a full disk; past the outage's bound)."""
        kept = self._kept.get(room_id)
        return kept is not None and kept.failed


def _place(room: Room, applied: int | None) -> tuple | None:
    """What the room's state is a function of: its tick, inputs applied and frozen flag."""
    return None if applied is None else (room.core.tick, applied, room.core.frozen)


def _signature(room: Room) -> tuple:
    return tuple((m.user, m.name, m.role, m.person) for m in room.users.values())
