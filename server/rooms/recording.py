"""A live room's session recorded: its core's input log, keyframes and state hashes (issue 19).

A :class:`Recorder` takes over a live core's ``log`` (:mod:`rooms.inputs`) and, at cycle
boundaries (the physics idle), hands out :class:`RecordingChunk` s to write: the inputs applied
since the last chunk, a :class:`StateMark` (the state hash) at the first boundary after each
``hash_interval_s`` of room time, and a keyframe (a :mod:`rooms.checkpoint` capture, encoded
off the loop by whoever writes the chunk) every ``keyframe_interval_s``. A :class:`Recording`
is what :class:`rooms.replayer.Replayer` plays: the chunks put together (the store keeps them,
:mod:`web.recordings` reads them back). No clock, no I/O here (docs/decisions/recording.md).

A mark names the log index as well as the tick: a join is applied between boundaries at the
tick the core is at, so "the state at tick T" depends on how many of T's inputs were applied.
The loop pays only a capture (array copies) for a mark: its hash is taken from the snapshot
when the chunk is written (on the paper box's 13,500 nodes the core's hash is 7 ms, its capture
0.6 ms: docs/performance/checkpoint.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

from . import checkpoint
from .checkpoint import CoreSnapshot
from .core import RoomCore
from .inputs import Input

#: Room time between state hashes, s (web.settings: SOFTROOM_RECORD_HASH_INTERVAL_S).
HASH_INTERVAL_S = 1.0
#: Room time between keyframes, s (SOFTROOM_RECORD_KEYFRAME_INTERVAL_S).
KEYFRAME_INTERVAL_S = 10.0
#: Inputs after which a chunk is handed out even if no hash is due (a frozen room's ticks do
#: not move, its requests still come) (SOFTROOM_RECORD_MAX_CHUNK_INPUTS).
MAX_CHUNK_INPUTS = 4096


class StateMark(NamedTuple):
    """The core's state hash once ``log_index`` inputs are applied, at ``tick``."""

    tick: int
    log_index: int
    state_hash: str


@dataclass(frozen=True)
class Keyframe:
    """The core's whole state at ``tick`` once ``log_index`` inputs are applied: a
    rooms.checkpoint blob."""

    tick: int
    log_index: int
    blob: bytes


@dataclass(frozen=True, eq=False)
class Capture:
    """The core captured at a boundary, at ``tick`` once ``log_index`` inputs are applied: a
    mark's state or a keyframe, not yet hashed or encoded (on any thread)."""

    tick: int
    log_index: int
    snapshot: CoreSnapshot

    def encode(self) -> Keyframe:
        return Keyframe(self.tick, self.log_index, checkpoint.encode(self.snapshot))


@dataclass(frozen=True, eq=False)
class RecordingChunk:
    """What a session added since its last chunk: ``inputs`` (log indices ``first_index`` on),
    its :attr:`marks` (``marked``: the captures they hash), perhaps a ``keyframe``; the
    recording is whole up to ``end_tick`` (and :attr:`end_index` inputs). ``number`` counts a
    session's chunks from 0; ``final``: the session ended with it."""

    number: int
    first_index: int
    inputs: tuple[Input, ...]
    marked: tuple[Capture, ...]
    keyframe: Capture | None
    end_tick: int
    final: bool = False

    @property
    def end_index(self) -> int:
        return self.first_index + len(self.inputs)

    @cached_property
    def marks(self) -> tuple[StateMark, ...]:
        """The state hashes, taken from the captures (on any thread: the writer's)."""
        return tuple(StateMark(m.tick, m.log_index, m.snapshot.state_hash) for m in self.marked)


@dataclass(frozen=True, eq=False)
class Recording:
    """A session to replay: every input from ``start_tick``, the keyframes (the first at
    ``start_tick``, log index 0) and the marks in order, whole up to ``end_tick``;
    ``complete``: the session ended cleanly (else it was cut off: a truncated recording).

    ValueError for parts that do not fit together (out of order, no first keyframe)."""

    inputs: list[Input]
    keyframes: list[Keyframe]
    hashes: list[StateMark]
    start_tick: int
    end_tick: int
    complete: bool

    def __post_init__(self) -> None:
        if not self.keyframes or (self.keyframes[0].tick, self.keyframes[0].log_index) != (
            self.start_tick, 0,
        ):  # fmt: skip
            raise ValueError(f"a recording needs a keyframe at its start tick {self.start_tick}")
        if self.end_tick < self.start_tick:
            raise ValueError(f"end tick {self.end_tick} before start tick {self.start_tick}")
        _check_order("input", [(e.tick, 0) for e in self.inputs], self.start_tick, self.end_tick)
        places = [(k.tick, k.log_index) for k in self.keyframes]
        _check_order("keyframe", places, self.start_tick, self.end_tick, len(self.inputs))
        places = [(m.tick, m.log_index) for m in self.hashes]
        _check_order("hash", places, self.start_tick, self.end_tick, len(self.inputs))

    @property
    def truncated(self) -> bool:
        return not self.complete

    @classmethod
    def from_chunks(cls, chunks: Sequence[RecordingChunk]) -> Recording:
        """A session's chunks put together, in order from chunk 0: complete if the last is
        final; one missing from the middle is a ValueError."""
        if not chunks or chunks[0].keyframe is None:
            raise ValueError("a recording starts with a chunk that holds its first keyframe")
        inputs: list[Input] = []
        keyframes: list[Keyframe] = []
        marks: list[StateMark] = []
        for expected, chunk in enumerate(chunks):
            if chunk.number != expected or chunk.first_index != len(inputs):
                raise ValueError(
                    f"chunk {chunk.number} (inputs from {chunk.first_index}) where chunk"
                    f" {expected} (inputs from {len(inputs)}) was expected"
                )
            inputs.extend(chunk.inputs)
            marks.extend(chunk.marks)
            if chunk.keyframe is not None:
                keyframes.append(chunk.keyframe.encode())
        last = chunks[-1]
        start = chunks[0].keyframe.tick
        return cls(inputs, keyframes, marks, start, last.end_tick, last.final)


def _check_order(
    what: str, places: list[tuple[int, int]], start: int, end: int, inputs: int | None = None
) -> None:
    """ValueError unless ``places`` (tick, log index) go forward within [start, end] and
    their log indices within the ``inputs`` recorded."""
    previous = (start, 0)
    for number, place in enumerate(places):
        tick, index = place
        if place < previous or tick > end or (inputs is not None and index > inputs):
            where = f"tick {tick}" if inputs is None else f"tick {tick} (log index {index})"
            raise ValueError(
                f"{what} {number} at {where}: out of order or outside the recording (ticks"
                f" {start} to {end})"
            )
        previous = place


class Recorder:
    """Records ``core``'s session from its tick now (module docstring); it takes over the
    core's ``log``. Intervals are in room time; a frozen or idle room's ticks do not move."""

    def __init__(
        self,
        core: RoomCore,
        *,
        hash_interval_s: float = HASH_INTERVAL_S,
        keyframe_interval_s: float = KEYFRAME_INTERVAL_S,
        max_chunk_inputs: int = MAX_CHUNK_INPUTS,
    ) -> None:
        for name, value in (("hash_interval_s", hash_interval_s),
                            ("keyframe_interval_s", keyframe_interval_s)):  # fmt: skip
            if not value > 0:
                raise ValueError(f"{name}: expected a positive number of seconds, got {value!r}")
        if max_chunk_inputs < 1:
            raise ValueError(f"max_chunk_inputs: expected >= 1, got {max_chunk_inputs!r}")
        self.core = core
        self._log: list[Input] = []
        core.log = self._log
        hz = core.config.physics_hz
        self.hash_ticks = max(1, round(hash_interval_s * hz))
        self.keyframe_ticks = max(1, round(keyframe_interval_s * hz))
        self.max_chunk_inputs = max_chunk_inputs
        self.start_tick = core.tick
        self.logged = 0  # inputs handed out in chunks
        self.chunks = 0
        self.finished = False
        self._hash_at = core.tick  # the first boundary takes both: the session's start
        self._keyframe_at = core.tick
        self._marked = (-1, -1)  # the place of the last mark

    @property
    def applied(self) -> int:
        """Inputs the core applied since the session started: with its tick, what its state
        is a function of (a replay's premise), so an unchanged pair is an unchanged state."""
        return self.logged + len(self._log)

    @property
    def keyframe_due(self) -> bool:
        """Whether the next :meth:`boundary` takes a keyframe (the caller may capture once
        for its own checkpoint too, and pass the snapshot)."""
        return not self.finished and self.core.tick >= self._keyframe_at

    @property
    def capture_due(self) -> bool:
        """Whether the next :meth:`boundary` captures the core (a mark or a keyframe), so that
        the caller may capture it first (off the event loop: web.keeper) and pass it."""
        core = self.core
        if self.finished or (core.tick < self._hash_at and len(self._log) < self.max_chunk_inputs):
            return False
        return self.keyframe_due or (core.tick, self.logged + len(self._log)) != self._marked

    @property
    def quiet(self) -> bool:
        """Whether the next :meth:`boundary` hands out nothing (no hash due, fewer than
        ``max_chunk_inputs`` waiting): the keeper's cycle asks this alone (web.keeper)."""
        return (not self.finished and self.core.tick < self._hash_at
                and len(self._log) < self.max_chunk_inputs)  # fmt: skip

    def boundary(self, snapshot: CoreSnapshot | None = None) -> RecordingChunk | None:
        """At a cycle boundary (the physics idle): the chunk to write, when a hash is due or
        ``max_chunk_inputs`` wait, else None. ``snapshot``: a rooms.checkpoint.capture of the
        core taken at this boundary, used instead of capturing again."""
        if self.finished:
            raise ValueError("the session's recording is finished")
        core = self.core
        if core.tick < self._hash_at and len(self._log) < self.max_chunk_inputs:
            return None
        if snapshot is not None and snapshot.tick != core.tick:
            raise ValueError(f"snapshot of tick {snapshot.tick} at tick {core.tick}")
        keyframe = self.keyframe_due
        if keyframe:
            self._keyframe_at = core.tick + self.keyframe_ticks
        self._hash_at = max(self._hash_at, core.tick + self.hash_ticks)
        return self._chunk(snapshot, keyframe, final=False)

    def finish(self, snapshot: CoreSnapshot | None = None) -> RecordingChunk:
        """The session's last chunk (the room closes): what is left, and a last mark.
        ``snapshot``: a capture of the core as it ends (taken off the loop, its physics
        stopped), used instead of capturing again."""
        if self.finished:
            raise ValueError("the session's recording is finished")
        if snapshot is not None and snapshot.tick != self.core.tick:
            raise ValueError(f"snapshot of tick {snapshot.tick} at tick {self.core.tick}")
        chunk = self._chunk(snapshot, False, final=True)
        self.finished = True
        return chunk

    def _chunk(self, snapshot: CoreSnapshot | None, keyframe: bool, final: bool) -> RecordingChunk:
        core = self.core
        inputs = tuple(self._log)
        self._log.clear()
        first, self.logged = self.logged, self.logged + len(inputs)
        place = (core.tick, self.logged)
        marked: tuple[Capture, ...] = ()
        if keyframe or place != self._marked:  # else this place has its mark
            snapshot = snapshot if snapshot is not None else checkpoint.capture(core)
            marked = (Capture(core.tick, self.logged, snapshot),)
            self._marked = place
        chunk = RecordingChunk(
            self.chunks, first, inputs, marked, marked[0] if keyframe else None, core.tick,
            final=final,
        )  # fmt: skip
        self.chunks += 1
        return chunk
