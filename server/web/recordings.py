"""Every open room's session recorded into the store (issue 19; docs/decisions/recording.md).

:class:`SessionRecorders` holds a :class:`rooms.recording.Recorder` per open room for the keeper
(web.keeper): a session starts when the room is built, before its loop runs (created, restored
or reopened), takes a chunk at the cycle boundaries the recorder says, and ends when the room
closes or the server stops, with the room's final assessment. Chunks are encoded (the inputs by
web.input_chunks; the keyframe as a rooms.checkpoint blob) and written on the store's writer
thread: the loop only drains the log and hashes the core (rooms.recording).

While the database cannot be reached the writes wait in memory (store.writer), bounded; a
chunk refused past the bound leaves a gap: the session is cut there (store.recordings
cut_session) and a new one starts, with its own keyframe, once the database answers again
(docs/decisions/store-outage.md).

This is also where the store's bytes become a :class:`rooms.recording.Recording` again
(:func:`load_recording`): the store imports no project package.
"""

from __future__ import annotations

import logging
import secrets
from collections.abc import Callable
from concurrent.futures import Future
from importlib.metadata import version
from typing import Any

import wire
from rooms import Room
from rooms import checkpoint as checkpoints
from rooms.checkpoint import CoreSnapshot
from rooms.inputs import Input, Joined
from rooms.recording import Keyframe, Recorder, Recording, RecordingChunk, StateMark
from store import recordings as stored
from store.fencing import FencedOut
from store.writer import StoreUnavailable, Wait, Writer

from . import input_chunks
from .settings import Settings

log = logging.getLogger("softroom.recordings")


def engine_version() -> str:
    """What records a session: the server's version, its checkpoint format and protocol."""
    return (
        f"softroom {version('softroom')}; checkpoint format {checkpoints.FORMAT_VERSION};"
        f" protocol {max(wire.SUPPORTED_VERSIONS)}"
    )


def new_session_id() -> str:
    return "s-" + secrets.token_urlsafe(9)  # 12 url-safe characters


def encode_inputs(entries: tuple[Input, ...] | list[Input]) -> bytes:
    return input_chunks.encode(entries)


def decode_inputs(data: bytes) -> list[Input]:
    """ValueError for bytes :func:`encode_inputs` did not write."""
    return input_chunks.decode(data)


#: What a write of a session's record or end holds in memory besides its captures, bytes.
RECORD_BYTES = 4096
#: What one input of a chunk holds in memory, bytes (an estimate: a few numbers in an object).
INPUT_BYTES = 256


def snapshot_bytes(snapshot: CoreSnapshot) -> int:
    """What a capture holds in memory until it is encoded and written."""
    return RECORD_BYTES + sum(array.nbytes for array in snapshot.arrays.values())


def chunk_bytes(chunk: RecordingChunk) -> int:
    captures = [*chunk.marked, *([chunk.keyframe] if chunk.keyframe is not None else [])]
    return (RECORD_BYTES + INPUT_BYTES * len(chunk.inputs)
            + sum(snapshot_bytes(c.snapshot) for c in captures))  # fmt: skip


def chunk_record(
    session_id: str, chunk: RecordingChunk, users: list[stored.SessionUser]
) -> stored.ChunkRecord:
    """``chunk`` as the store keeps it (encodes its keyframe: on the writer thread)."""
    keyframe = None
    if chunk.keyframe is not None:
        encoded = chunk.keyframe.encode()
        keyframe = stored.KeyframeRecord(encoded.tick, encoded.log_index, encoded.blob)
    return stored.ChunkRecord(
        session_id, chunk.number, chunk.first_index, chunk.end_index, chunk.end_tick,
        encode_inputs(chunk.inputs), [(m.tick, m.log_index, m.state_hash) for m in chunk.marks],
        keyframe, users,
    )  # fmt: skip


def load_recording(connection, session_id: str) -> tuple[stored.SessionRecord, Recording] | None:
    """The session and its recording, up to its last whole chunk (store.recordings); None for
    no such session. ValueError for a recording that cannot be read (a damaged chunk, or one
    with no first keyframe: the server was killed before its first chunk was written)."""
    loaded = stored.load_recording(connection, session_id)
    if loaded is None:
        return None
    record, parts = loaded
    entries: list[Input] = []
    for data in parts.inputs:
        entries.extend(decode_inputs(data))
    recording = Recording(
        entries,
        [Keyframe(k.tick, k.log_index, k.blob) for k in parts.keyframes],
        [StateMark(*mark) for mark in parts.marks],
        record.start_tick,
        parts.end_tick,
        record.complete,
    )
    return record, recording


class SessionRecorders:
    """The sessions of a server's open rooms (module docstring); ``wall`` the records' clock."""

    def __init__(self, writer: Writer, settings: Settings, wall) -> None:
        self.writer, self.settings, self.wall = writer, settings, wall
        self._recorders: dict[str, tuple[str, Recorder]] = {}
        self._failed: set[str] = set()
        #: Rooms whose session lost a chunk (past the outage's bound): cut and started anew.
        self._gaps: set[str] = set()
        self._specs: dict[str, dict[str, Any]] = {}
        self._started_users: dict[str, list[stored.SessionUser]] = {}
        #: A room's lease's fence for its writes (web.workers; store.fencing), None unleased.
        self.fence: Callable[[str], int | None] = lambda room_id: None
        #: Called from the writer's thread with a room and the fence of its write that was
        #: fenced out: another worker took the room over (web.workers).
        self.on_fenced_out: Callable[[str, int], None] = lambda room_id, fence: None

    def start(
        self, room: Room, *, source: dict, material: dict | None, options: dict,
        first: CoreSnapshot | None = None,
    ) -> str:  # fmt: skip
        """Start recording ``room`` (built, its loop not started: nothing runs its physics);
        ``source``, ``material``, ``options`` as its record holds them; ``first``: its core
        captured now (rooms.checkpoint.prepare, on a thread). The session's id."""
        if room.id in self._recorders:
            raise ValueError(f"room {room.id!r} is recording its session already")
        spec = {"source": source, "material": material, "options": options}
        self._specs[room.id] = spec
        session_id, recorder = self._start(room, spec)
        chunk = recorder.boundary(first)  # the start: its keyframe
        assert chunk is not None
        self._write_chunk(room, session_id, chunk)
        return session_id

    def session_id(self, room_id: str) -> str | None:
        held = self._recorders.get(room_id)
        return None if held is None else held[0]

    def applied(self, room_id: str) -> int | None:
        """The inputs ``room_id``'s core applied in its session (rooms.recording.Recorder);
        None for a room not recorded."""
        held = self._recorders.get(room_id)
        return None if held is None else held[1].applied

    def capture_due(self, room_id: str) -> bool:
        """Whether ``room_id``'s next :meth:`boundary` captures its core (rooms.recording)."""
        held = self._recorders.get(room_id)
        return held is not None and held[1].capture_due

    def quiet(self, room_id: str) -> bool:
        """Whether :meth:`boundary` would do nothing now: no chunk due (rooms.recording's
        ``Recorder.quiet``) and no gap to cut; true for a room not recorded."""
        if room_id in self._gaps:
            return False
        held = self._recorders.get(room_id)
        return held is None or held[1].quiet

    def boundary(self, room: Room, snapshot: CoreSnapshot | None = None) -> None:
        """A cycle boundary of ``room`` (the physics idle): write the chunk its recorder hands
        out, if any. ``snapshot``: a capture taken at this boundary."""
        held = self._recorders.get(room.id)
        if held is None:
            return  # not a room the keeper keeps
        session_id, recorder = held
        chunk = recorder.boundary(snapshot)
        if room.id in self._gaps:
            self._after_gap(room, session_id)
        elif chunk is not None:
            self._write_chunk(room, session_id, chunk)

    def _after_gap(self, room: Room, session_id: str) -> None:
        """A chunk of ``room``'s session was lost: nothing more of that session is written;
        once the database answers, the session is cut at its last whole chunk and a new one
        starts here (a keyframe: the physics is idle at a boundary)."""
        if self.writer.down is not None or self.writer.held_bytes:
            return
        self._gaps.discard(room.id)
        self._cut(room, session_id)
        del self._recorders[room.id]
        log.warning("room %s: its recording %s has a gap; a new one starts at tick %d",
                    room.id, session_id, room.core.tick)  # fmt: skip
        self.start(room, **self._specs[room.id])

    def _cut(self, room: Room, session_id: str) -> Future:
        ended, fence = self.wall(), self.fence(room.id)
        return self._submit(
            room.id, lambda c: stored.cut_session(c, session_id, ended, fence), RECORD_BYTES
        )

    def _start(self, room: Room, spec: dict[str, Any]) -> tuple[str, Recorder]:
        settings = self.settings
        recorder = Recorder(
            room.core, hash_interval_s=settings.record_hash_interval_s,
            keyframe_interval_s=settings.record_keyframe_interval_s,
            max_chunk_inputs=settings.record_max_chunk_inputs,
        )  # fmt: skip
        session_id = new_session_id()
        # The rates it runs at, whatever the server's defaults are when it is replayed (a
        # keyframe restores only on a room of the same rates: rooms.checkpoint).
        rates = {"physics_hz": room.config.physics_hz, "send_hz": room.config.send_hz}
        spec = {**spec, "options": {**spec["options"], **rates}}
        record = stored.SessionRecord(
            id=session_id, room_id=room.id, owner_id=room.owner_id or "", engine=engine_version(),
            started_at=self.wall(), start_tick=room.core.tick, end_tick=room.core.tick, **spec,
        )  # fmt: skip
        fence = self.fence(room.id)
        self._submit(room.id, lambda c: stored.start_session(c, record, fence), RECORD_BYTES)
        self._started_users[room.id] = _present(room)
        self._recorders[room.id] = (session_id, recorder)
        return session_id, recorder

    def _write_chunk(self, room: Room, session_id: str, chunk: RecordingChunk) -> Future:
        users = self._started_users.pop(room.id, []) if chunk.number == 0 else []
        users += [_user(room, e) for e in chunk.inputs if isinstance(e, Joined)]
        fence = self.fence(room.id)
        return self._submit(
            room.id, lambda c: stored.add_chunk(c, chunk_record(session_id, chunk, users), fence),
            chunk_bytes(chunk), chunk=True,
        )  # fmt: skip

    def finish(self, room: Room, snapshot: CoreSnapshot | None = None) -> Future | None:
        """``room`` closed (its loop stopped): its last chunk and the session's end, with the
        room's assessment (rooms.assessment, when the core has one). None: no session.
        ``snapshot``: its core captured since it stopped (off the loop)."""
        held = self._recorders.pop(room.id, None)
        if held is None:
            return None
        session_id, recorder = held
        self._specs.pop(room.id, None)
        last = recorder.finish(snapshot)
        if room.id in self._gaps:  # it ends at its gap, not complete
            self._gaps.discard(room.id)
            return self._cut(room, session_id)
        self._write_chunk(room, session_id, last)
        assessment = _assessment(room)
        ended, fence = self.wall(), self.fence(room.id)
        return self._submit(
            room.id, lambda c: stored.finish_session(c, session_id, ended, assessment, fence),
            RECORD_BYTES,
        )  # fmt: skip

    def _submit(self, room_id: str, write, nbytes: int, chunk: bool = False) -> Future:
        """``write`` of ``room_id``'s recording, waiting through an outage for ``nbytes``; a
        ``chunk`` refused past the outage's bound leaves a gap in the session."""
        future = self.writer.submit(write, Wait(nbytes))

        def done(result: Future) -> None:
            error = result.exception()
            if isinstance(error, FencedOut):  # not a failure to save: the room is not ours
                self.on_fenced_out(room_id, error.fence)
                return
            if error is not None and room_id not in self._failed:
                log.error("room %s: its recording could not be written: %s", room_id, error)
            (self._failed.add if error is not None else self._failed.discard)(room_id)
            if chunk and isinstance(error, StoreUnavailable):
                self._gaps.add(room_id)

        future.add_done_callback(done)
        return future

    def not_saved(self, room_id: str) -> bool:
        """Whether the room's last recording write failed, or its session has a gap not yet
        cut (REST and figures say so)."""
        return room_id in self._failed or room_id in self._gaps


def _present(room: Room) -> list[stored.SessionUser]:
    """The users in the core when its session starts (a restored room's)."""
    return [
        stored.SessionUser(u.user, u.name, u.role, _person(room, u.user))
        for u in room.core.users.values()
    ]


def _user(room: Room, entry: Joined) -> stored.SessionUser:
    return stored.SessionUser(entry.user, entry.name, entry.role, _person(room, entry.user))


def _person(room: Room, user: int) -> str | None:
    member = room.users.get(user)
    return None if member is None else member.person


def _assessment(room: Room) -> dict | None:
    """The room's live assessment (rooms.assessment's Assessor on the core, issue 19), if any."""
    assessor = getattr(room.core, "assessor", None)
    if assessor is None:
        return None
    try:
        return assessor.result()
    except Exception as error:  # the session's end must still be recorded
        log.error("room %s: its assessment failed: %s", room.id, error)
        return None
