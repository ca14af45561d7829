"""What each client holds, and the delta that brings it to the room's state (SPEC §1.6, §8.3).

Frames go out as displacements from the welcome's rest geometry, quantised in a fixed box of
± ``box_margin_m`` (SPEC §8.4): a 5 cm box has a quantum of 1.5 µm. A frame whose displacements
leave the box goes out in the full float32 form instead.

Per client, :class:`SendState` keeps ``held``, the (N, 3) float32 positions the client has once it
has applied every frame sent (computed with the decoder's own arithmetic, so it is exact), and the
nodes carried by frames after the delta's base (the last acked frame, or the last snapshot). A
delta carries every node whose position differs from ``held`` by more than the threshold, plus
every node a frame after the base carried. So a client that applies frames as they come, or one
that only holds the base, ends up with the room's state; a client that skipped frames (the room
coalesces them when it falls behind) is still exact: nothing is relative to a frame it missed.

A node is sent when what the client would hold for it now differs from what it holds by more than
the threshold (both quantised, so rounding never resends a node at rest). Error bound of what a
client reconstructs, per axis: threshold + step/2 + float32 rounding.

Only nodes whose value changed since a client's previous frame can have moved for it (a node
unchanged since then was either sent then or within the threshold then, and still is), so the
quantiser keeps the set of changed nodes of its last shares and each client compares only those
(:meth:`Quantiser.changed_since`): comparing every node per client per send was a large share of
a loaded server's CPU for a few hundred moving nodes (docs/performance/server.md).

Watchers (observers and instructors) follow a view of their role instead (:mod:`rooms.watch`):
their frames are encoded once per group of watchers in step, and :meth:`SendState.follow` and
:meth:`SendState.restart` only number them.

The compiled loops (the share's quantisation, a client's delta, a reused delta's row copy and
comparison) are :mod:`rooms.delta_kernels`.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

import wire

from .delta_kernels import collect_delta, copy_rows, quantise_share, same_values


@dataclass(frozen=True, eq=False)
class Shared:
    """One send's room state, computed once for every client.

    Attributes:
        tick, time_s: the room clock.
        position: (N, 3) float64 m, the server's positions.
        value: (N, 3) float32, what goes on the wire (displacements from rest).
        held: (N, 3) float32, what a client holds after applying ``value`` for a node.
        box: the quantisation box, or None for the full form.
        serial: this share's number, 1, 2, ... (see Quantiser.changed_since).
        quantised: (N, 3) uint16, ``value`` on ``box``'s grid (SPEC §8.4), or None without a
            box: quantised once per share, not once per client.
    """

    tick: int
    time_s: float
    position: np.ndarray
    value: np.ndarray
    held: np.ndarray
    box: wire.Box | None
    serial: int = 0
    quantised: np.ndarray | None = None


class Quantiser:
    """Turns the room's positions into wire values, with the decoder's arithmetic (SPEC §8.4)."""

    #: How many shares back :meth:`changed_since` remembers (a client further behind is compared
    #: on every node).
    HISTORY = 64

    def __init__(self, rest_position: np.ndarray, margin_m: float, quantised: bool = True) -> None:
        self.rest32 = np.asarray(rest_position, dtype=np.float32)
        self.rest = np.asarray(rest_position, dtype=np.float64)
        self.quantised = quantised
        margin = float(margin_m)
        self.box = wire.Box.around(np.array([[-margin] * 3, [margin] * 3]))
        self._min = np.asarray(self.box.minimum, dtype=np.float64)
        self._step = np.asarray(self.box.step, dtype=np.float64)
        self._serial = 0
        self._previous_held: np.ndarray | None = None
        self._changes: deque[tuple[int, np.ndarray | None]] = deque(maxlen=self.HISTORY)
        #: The last answer of changed_since: (the latest share's serial, the serial asked, the
        #: nodes), which the clients only read.
        self._known: tuple[int, int, np.ndarray | None] = (-1, -1, None)

    @property
    def half_step_m(self) -> float:
        return float(self._step.max() / 2)

    def shared(self, tick: int, time_s: float, position: np.ndarray) -> Shared:
        position = np.array(position, dtype=np.float64)
        n = len(position)
        value = np.empty((n, 3), np.float32)
        held = np.empty((n, 3), np.float32)
        q = np.empty((n, 3), np.uint16)
        previous = self._previous_held
        changed_out = np.empty(n if previous is not None else 0, np.int64)
        in_box, count = quantise_share(
            position, self.rest, self.rest32, self._min, self._step, self.quantised,
            previous if previous is not None else held, previous is not None, value, held, q,
            changed_out,
        )  # fmt: skip
        box = self.box if in_box else None  # SPEC §8.4: outside the box, the full form
        self._serial += 1
        changed = changed_out[:count].copy() if previous is not None else None
        self._changes.append((self._serial, changed))
        self._previous_held = held
        return Shared(tick, time_s, position, value, held, box, self._serial, q if in_box else None)

    def changed_since(self, serial: int) -> np.ndarray | None:
        """Nodes whose held value changed in the shares after ``serial``, or None if unknown
        (``serial`` older than the history): then every node must be compared."""
        if not self._changes or self._changes[0][0] > serial + 1:
            return None
        known_at, known_serial, known = self._known
        if known_at == self._serial and known_serial == serial:
            return known  # the clients of one send mostly ask for one serial
        known = self._changes_after(serial)
        self._known = (self._serial, serial, known)
        return known

    def _changes_after(self, serial: int) -> np.ndarray | None:
        parts = []
        for number, changed in self._changes:
            if number > serial:
                if changed is None:
                    return None
                parts.append(changed)
        if not parts:
            return np.zeros(0, np.int64)
        return parts[0] if len(parts) == 1 else np.unique(np.concatenate(parts))


class SendState:
    """One connection's frame numbering and what its client holds (module docstring).

    ``clock``: the room's, s; it times each frame's round trip to its ack (None: not timed).
    """

    def __init__(
        self,
        node_count: int,
        threshold_m: float,
        max_history: int = 4096,
        *,
        clock: Callable[[], float] | None = None,
    ) -> None:
        self.node_count = node_count
        self._clock = clock
        self.threshold = float(threshold_m)
        self.held: np.ndarray | None = None
        self.frame_seq = 0
        self.snapshot_seq = 0
        self.acked = 0
        self.max_history = max_history
        self._sent: deque[tuple[int, float]] = deque()  # (frame seq, time sent) for the RTT
        # The nodes of the last frame sent. Each delta carries every node of the frames after
        # its base, so the last one carries them all: while it is not acked, the next delta
        # carries its nodes too (once it is, nothing earlier is owed): O(1) per send, not
        # O(frames in flight) (docs/decisions/owed-nodes.md).
        self._last_nodes: np.ndarray | None = None
        self.last_rtt_s: float | None = None
        self.last_serial = 0  # the share this client's last frame was made from

    @property
    def base_seq(self) -> int:
        return max(self.acked, self.snapshot_seq)

    @property
    def frame_lag(self) -> int:
        """Frames sent but not acked."""
        return self.frame_seq - self.acked

    def snapshot(self, shared: Shared, encoded: bytes | None = None) -> bytes:
        """A snapshot of ``shared`` for this client; ``encoded``: one already made of it, to
        number for this client (the joins of one cycle share it: wire.renumber_frame)."""
        self.restart(shared.serial)
        self.held = shared.held.copy()
        if encoded is not None:
            return wire.renumber_frame(encoded, self.frame_seq, 0)
        return wire.encode_snapshot(
            self.frame_seq, shared.tick, shared.time_s, shared.value, box=shared.box,
            displacement=True,
        )  # fmt: skip

    def delta(self, shared: Shared, changed: np.ndarray | None = None) -> bytes:
        """The next delta, or a snapshot when the client holds nothing yet.

        ``changed``: the nodes that changed since this client's last frame
        (Quantiser.changed_since(last_serial)), or None to compare every node.
        """
        if self.held is None:
            return self.snapshot(shared)
        owed = self._last_nodes if self.frame_seq > self.base_seq else None
        made = _MADE.find(shared, self, owed)
        if made is not None:  # a client in step with one before it: its delta, renumbered
            copy_rows(self.held, shared.held, made.nodes)  # not numpy's slow fancy indexing
            return wire.renumber_frame(made.frame, *self._numbered(shared, made.nodes))
        held_before = self.held.copy()
        touched = np.zeros(self.node_count, dtype=bool)
        if owed is not None:
            touched[owed] = True
        # Compared on what the client would hold: a node at rest is never resent for rounding.
        # The frame carries the nodes that moved and those of the frames after its base, so
        # the moved ones join the touched set and the frame carries that whole set.
        if changed is None:
            changed = np.arange(self.node_count)
        source = shared.quantised if shared.quantised is not None else shared.value
        index_out = np.empty(self.node_count, np.uint32)
        values_out = np.empty((self.node_count, 3), source.dtype)
        count = collect_delta(
            changed, shared.held, self.held, touched, self.threshold, source, index_out,
            values_out,
        )  # fmt: skip
        index = index_out[:count].copy()  # kept in the history: not a view of a full buffer
        values = values_out[:count]
        made = _Made(self.last_serial, self.threshold, owed, held_before, index, b"")
        frame_seq, base = self._numbered(shared, index)
        frame = _encode_delta(shared, frame_seq, base, index, values, self.node_count)
        _MADE.keep(shared, made._replace(frame=frame))
        return frame

    def _numbered(self, shared: Shared, index: np.ndarray) -> tuple[int, int]:
        """The next delta, of ``index``'s nodes, made from ``shared``: (frame_seq, base_seq)."""
        self.last_serial = shared.serial
        base = self.base_seq
        self.frame_seq += 1
        self._record(self.frame_seq, index)
        return self.frame_seq, base

    def restart(self, serial: int) -> int:
        """Number a snapshot made from state ``serial``; returns its frame_seq. ``held`` is
        dropped: :meth:`snapshot` sets it, a watch view (rooms.watch) holds it instead."""
        self.last_serial = serial
        self.frame_seq += 1
        self.snapshot_seq = self.frame_seq
        self.held = None
        self._sent.clear()
        self._record(self.frame_seq, None)
        return self.frame_seq

    def follow(self, serial: int) -> tuple[int, int]:
        """Number this client's next frame of a watch view (rooms.watch), which brings it from
        its previous frame, its base, to the view's state ``serial``. Returns (frame_seq,
        base_seq). ``held`` is dropped (the view keeps it)."""
        base = self.frame_seq
        self.frame_seq += 1
        self.last_serial = serial
        self.held = None
        self._record(self.frame_seq, None)
        return self.frame_seq, base

    def _record(self, seq: int, index: np.ndarray | None) -> None:
        """A frame sent: remember when (for its ack's round trip) and the nodes it carries."""
        self._sent.append((seq, self._clock() if self._clock is not None else math.nan))
        self._last_nodes = index
        if len(self._sent) > self.max_history:  # a client that never acks
            self._sent.popleft()

    def ack(self, frame: int) -> float | None:
        """The client holds ``frame``; returns the round-trip time of that frame, s, if known."""
        if frame <= self.acked or frame > self.frame_seq:
            return None
        self.acked = frame
        rtt = None
        while self._sent and self._sent[0][0] <= frame:
            seq, sent_at = self._sent.popleft()
            if seq == frame and self._clock is not None:
                rtt = self._clock() - sent_at
        self.last_rtt_s = rtt if rtt is not None else self.last_rtt_s
        return rtt


class _Made(NamedTuple):
    """A delta made from one share for a client that held ``held`` (its last frame from share
    ``last_serial``, ``owed`` the nodes of its unacked last frame), before it was sent."""

    last_serial: int
    threshold: float
    owed: np.ndarray | None
    held: np.ndarray
    nodes: np.ndarray
    frame: bytes


class _MadeDeltas:
    """The deltas made from the latest share, for clients in step to reuse: trainees who ack
    every frame hold the same state and are owed the same nodes, so their deltas differ only
    in their numbers (SPEC §1.6); each found costs a comparison of what they hold, not a
    collection and an encoding (docs/performance/server.md, session 31). Only the event loop
    makes deltas (rooms.broadcast), so one list serves the process; a new share clears it."""

    #: Different deltas of one share kept (clients out of step get their own).
    KEPT = 4

    def __init__(self) -> None:
        self._shared: Shared | None = None
        self._made: list[_Made] = []

    def find(self, shared: Shared, state: SendState, owed: np.ndarray | None) -> _Made | None:
        if shared is not self._shared:
            return None
        held = state.held
        for made in self._made:
            if made.last_serial != state.last_serial or made.threshold != state.threshold:
                continue
            # A client in step is owed the very array the first one was (its last frame's
            # nodes, shared when renumbered): compared by identity before by value.
            if made.owed is not owed and (
                made.owed is None or owed is None or not np.array_equal(made.owed, owed)
            ):
                continue
            if held is not None and same_values(made.held, held):
                return made
        return None

    def keep(self, shared: Shared, made: _Made) -> None:
        if shared is not self._shared:
            self._shared, self._made = shared, []
        if len(self._made) < self.KEPT:
            self._made.append(made)


_MADE = _MadeDeltas()


def _encode_delta(shared: Shared, frame_seq: int, base_seq: int, index: np.ndarray,
                  values: np.ndarray, node_total: int) -> bytes:  # fmt: skip
    """A delta of ``index``'s ``values`` in the share's wire form: quantised, or the full form
    outside the box (SPEC §8.4)."""
    if shared.quantised is not None and shared.box is not None:
        return wire.encode_quantised_delta(frame_seq, base_seq, shared.tick, shared.time_s, index,
                                           values, node_total=node_total, box=shared.box,
                                           displacement=True)  # fmt: skip
    return wire.encode_delta(frame_seq, base_seq, shared.tick, shared.time_s, index, values,
                             node_total=node_total, box=shared.box, displacement=True)  # fmt: skip


def warm_up() -> None:
    """Compile the delta's kernels (rooms.delta_kernels; see tissue.warmup) for both wire
    forms, on two nodes."""
    quantiser = Quantiser(np.zeros((2, 3)), 0.05)
    quantiser.shared(0, 0.0, np.zeros((2, 3)))
    quantiser.shared(1, 0.001, np.full((2, 3), 1.0))  # outside the box, compared
    held = np.zeros((2, 3), np.float32)
    for source in (np.zeros((2, 3), np.uint16), np.zeros((2, 3), np.float32)):
        collect_delta(
            np.arange(2), held + 1.0, held.copy(), np.zeros(2, dtype=bool), 0.5, source,
            np.empty(2, np.uint32), np.empty((2, 3), source.dtype),
        )  # fmt: skip
    copy_rows(held, held + 1.0, np.arange(2, dtype=np.uint32))
    same_values(held, held + 1.0)
