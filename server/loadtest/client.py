"""One scripted WebSocket client: a trainee that grabs and drags, or an observer that watches.

Each client counts what it sees in :class:`Counters` and, for a trainee, the latency of each of
its drags (the definition is in :mod:`loadtest`). Every loop is bounded by the run's deadline
and its stop event; nothing waits without a timeout.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np
import websockets

import wire

from .script import Script, choose_node, drag_offset, grabbable_nodes

#: How the server's encoder starts a ``forces`` message (type first: wire.encode_control).
_FORCES_PREFIX = '{"type":"forces",'
MAX_MESSAGE_BYTES = int(wire.LIMITS["max_binary_bytes"])
MAX_MOVES = 4  # moved answers followed in a row (SPEC §1.7)
MOVED_RETRY_S = 0.5  # after a moved without location (a room being taken over)
ANSWER_TIMEOUT_S = 5.0  # a grab not answered in this long counts as an error
OBSERVER_PING_S = 5.0  # observers ping this often (SPEC §1.5 wants one every 30 s)
_OUR_CLOSES = (1000, 1001)  # the server's answer to our own close
#: How long our own close waits for the server's answer before dropping the connection (then
#: counted as a disconnect, 1006): uvicorn's own close timeout, since a server busy with its
#: rooms' cycles may answer a close after a few seconds without losing anything.
CLOSE_TIMEOUT_S = 10.0
#: Most often an observer acks, s: as the browser client does (WATCHER_ACK_INTERVAL_MS in
#: client/src/net/connection.js; its deltas are based on its previous frame, SPEC §1.6).
WATCHER_ACK_INTERVAL_S = 0.25
GO_TIMEOUT_S = 120.0  # the longest a joined client waits for the others before it gives up


@dataclass
class Counters:
    """What one client saw. Bytes are WebSocket message payloads as received (after any
    permessage-deflate), which is what the server counts as written."""

    bytes_in: int = 0
    messages_in: int = 0
    messages_out: int = 0
    snapshots: int = 0
    deltas: int = 0
    delta_nodes: int = 0
    drags_sent: int = 0
    pings_sent: int = 0
    grabs_sent: int = 0
    grabs_granted: int = 0
    grabs_refused: int = 0
    releases: int = 0
    stats_messages: int = 0
    drags_unmatched: int = 0
    moves: int = 0  # moved answers followed (SPEC §1.7)
    errors: Counter = field(default_factory=Counter)

    def copy(self) -> Counters:
        return Counters(**{**self.__dict__, "errors": Counter(self.errors)})


@dataclass
class Sample:
    """One drag's latency: sent at ``t_s`` (run clock, s), reflected after ``latency_s``,
    first showing its contact node after ``visible_s`` (None when the grab ended first)."""

    t_s: float
    latency_s: float
    visible_s: float | None = None


class ScriptedClient:
    """Shared by trainees and observers: connect, join, read, ack, count."""

    role = "observer"

    def __init__(self, ws_url: str, room: str, credential: str, name: str, clock0: float,
                 compression: str | None = "deflate") -> None:  # fmt: skip
        self.ws_url, self.room, self.credential, self.name = ws_url, room, credential, name
        self.clock0 = clock0
        self.compression = compression
        self.counters = Counters()
        self.seq = 0
        self.client_id: int | None = None
        self.connected = False
        self.disconnected: tuple[int | None, str] | None = None  # (close code, reason)
        self.joined_url = ""
        self.closing = False
        self.ws = None
        self.rest: np.ndarray | None = None
        self.triangle: np.ndarray | None = None
        self.deadline = 0.0  # run clock, s: act stops here
        self.last_ack_s = -float("inf")

    def now(self) -> float:
        return time.perf_counter() - self.clock0

    def next_seq(self) -> int:
        self.seq += 1
        return self.seq

    async def send(self, message: wire.Message) -> None:
        await self.ws.send(wire.encode_control(message))
        self.counters.messages_out += 1

    async def connect(self, timeout_s: float = 30.0) -> bool:
        """Open, join and read the welcome, following ``moved`` answers (SPEC §1.7: at most
        MAX_MOVES in a row; without a location, from ``ws_url`` again after MOVED_RETRY_S);
        False (counted as an error) if that fails."""
        url, moves = self.ws_url, 0
        while True:
            answer = await self._join_at(url, timeout_s)
            if not isinstance(answer, wire.Error) or moves >= MAX_MOVES:
                return answer is True
            moves += 1
            self.counters.moves += 1
            url = answer.location or self.ws_url
            if answer.location is None:
                await asyncio.sleep(MOVED_RETRY_S)

    async def _join_at(self, url: str, timeout_s: float) -> bool | wire.Error:
        """True once welcomed; the ``moved`` error; False for any other failure."""
        try:
            self.ws = await asyncio.wait_for(
                websockets.connect(
                    url, max_size=MAX_MESSAGE_BYTES, ping_interval=None,
                    close_timeout=CLOSE_TIMEOUT_S, compression=self.compression,
                ),
                timeout_s,
            )  # fmt: skip
            join = wire.Join(seq=self.next_seq(), room=self.room, role=self.role,
                             credentials=self.credential, protocol=wire.PROTOCOL_VERSION,
                             client=self.name)  # fmt: skip
            await self.send(join)
            while True:
                data = await asyncio.wait_for(self.ws.recv(), timeout_s)
                self._count(data)
                if isinstance(data, bytes):
                    break
                message = wire.decode_control(data, sender="server")
                if message.type == "error":
                    await self.ws.close()
                    if message.code == "moved":
                        return message
                    self.counters.errors[f"join:{message.code}"] += 1
                    return False
            welcome = wire.decode_binary(data)
            if not isinstance(welcome, wire.WelcomeFrame):
                raise wire.ProtocolError("bad_kind", "expected the welcome first")
            self.client_id = welcome.welcome.client_id
            self.joined_url = url  # where the moves led (SPEC §1.7)
            self.rest = welcome.rest_position.astype(np.float64)
            self.triangle = welcome.triangle
            self.connected = True
            return True
        except (OSError, TimeoutError, websockets.WebSocketException, wire.ProtocolError) as error:
            self.counters.errors[f"connect:{type(error).__name__}"] += 1
            if self.ws is not None:
                with contextlib.suppress(Exception):
                    await self.ws.close()
            return False

    def _count(self, data) -> None:
        self.counters.messages_in += 1
        self.counters.bytes_in += len(data) if isinstance(data, bytes) else len(data.encode())

    async def read(self) -> None:
        """Every message until the connection closes; a close we did not start is a disconnect."""
        try:
            async for data in self.ws:
                self._count(data)
                if isinstance(data, bytes):
                    await self.on_binary(data)
                elif self.role == "observer" and data.startswith(_FORCES_PREFIX):
                    # Every user's reaction force at the send rate (SPEC §7.9). Observers only
                    # count them; the trainee each entry is about decodes and checks its own
                    # `force`. (When they came as one `force` per user, 300 a second per
                    # observer with 10 trainees, decoding text took 26 % of the load generator's
                    # samples at 10 trainees + 30 observers, py-spy; skipping them took its CPU
                    # at 10 + 20 from 0.36–0.39 to 0.28–0.30 cores.)
                    continue
                else:
                    try:
                        message = wire.decode_control(data, sender="server")
                    except wire.ProtocolError as error:
                        self.counters.errors[f"decode:{error.code}"] += 1
                        continue
                    self.on_message(message)
        except websockets.ConnectionClosed:
            pass
        finally:
            code = self.ws.close_code
            if not self.closing or code not in _OUR_CLOSES:
                self.disconnected = (code, self.ws.close_reason or "")
            self.connected = False
            self.on_closed()

    async def on_binary(self, data: bytes) -> None:
        """Observers read only the state header (enough to ack), not the positions."""
        try:
            header = wire.read_frame_header(data)
        except wire.ProtocolError as error:
            self.counters.errors[f"decode:{error.code}"] += 1
            return
        if not isinstance(header, wire.StateHeader):
            return
        self._state_frame(header.kind == "snapshot", header.node_count)
        now = self.now()
        if now - self.last_ack_s >= WATCHER_ACK_INTERVAL_S:
            self.last_ack_s = now
            await self.send(wire.Ack(seq=self.next_seq(), frame=header.frame_seq))

    def _state_frame(self, snapshot: bool, nodes: int) -> None:
        if snapshot:
            self.counters.snapshots += 1
        else:
            self.counters.deltas += 1
            self.counters.delta_nodes += nodes

    def on_message(self, message: wire.Message) -> None:
        kind = message.type
        if kind == "error":
            self.counters.errors[message.code] += 1
        elif kind == "stats":
            self.counters.stats_messages += 1

    def on_closed(self) -> None:
        pass

    async def act(self, stop: asyncio.Event, deadline: float) -> None:
        """What the client does while connected: observers ping now and then."""
        while not stop.is_set() and self.connected and self.now() < deadline:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), min(OBSERVER_PING_S, deadline - self.now()))
            if self.connected and not stop.is_set():
                await self._safe_send(wire.Ping(seq=self.next_seq(), time_s=self.now()))

    async def _safe_send(self, message: wire.Message) -> bool:
        try:
            await self.send(message)
            return True
        except websockets.ConnectionClosed:
            return False

    async def run(self, stop: asyncio.Event, go: asyncio.Event, joined: asyncio.Event) -> None:
        """Connect and join, tell ``joined``; once ``go`` is set act until ``stop`` or the run
        clock passes ``self.deadline`` (set before ``go``); close."""
        try:
            ok = await self.connect()
        finally:
            joined.set()
        if not ok:
            return
        reader = asyncio.create_task(self.read())
        clean = False
        try:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(go.wait(), GO_TIMEOUT_S)
            if go.is_set():
                await self.act(stop, self.deadline)
            clean = True
        except websockets.ConnectionClosed:
            pass  # the reader records who closed and why
        finally:
            self.closing = clean and not self.disconnected
            with contextlib.suppress(Exception):
                await asyncio.wait_for(self.ws.close(), 5)
            with contextlib.suppress(Exception):
                await asyncio.wait_for(reader, 5)
            reader.cancel()


class Trainee(ScriptedClient):
    """Grabs surface nodes, drags them along smooth paths at ``script.drag_hz``, releases,
    re-grabs; some grabs aim at nodes others hold and are refused."""

    role = "trainee"

    def __init__(self, *args, script: Script, rng: np.random.Generator, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.script, self.rng = script, rng
        self.samples: list[Sample] = []
        self.held: dict[int, int] = {}  # node → user, from lock events (SPEC §7.7)
        self.pending: deque[list] = deque()  # [ping seq, sent at, server time or None]
        self.by_ping: dict[int, list] = {}
        self.unseen: list[Sample] = []  # reflected, contact node not yet in a frame
        self.node: int | None = None  # the contact node while a grab is held
        self.answer: asyncio.Future | None = None
        self.answer_seq: int | None = None

    async def on_binary(self, data: bytes) -> None:
        """Reads the state header, and the contact node's entry only while a reflected drag
        waits to show it (``wire.read_node``): decoding every position of every frame had been
        the trainees' costliest step (docs/performance/capacity.md)."""
        try:
            header = wire.read_frame_header(data)
        except wire.ProtocolError as error:
            self.counters.errors[f"decode:{error.code}"] += 1
            return
        if not isinstance(header, wire.StateHeader):
            return
        now = self.now()
        self._state_frame(header.kind == "snapshot", header.node_count)
        await self.send(wire.Ack(seq=self.next_seq(), frame=header.frame_seq))
        pending = self.pending
        while pending and pending[0][2] is not None and header.time_s > pending[0][2]:
            ping, sent, _ = pending.popleft()
            self.by_ping.pop(ping, None)
            sample = Sample(sent, now - sent)
            self.samples.append(sample)
            self.unseen.append(sample)
        if self.unseen and self.node is not None:
            try:
                shown = wire.read_node(data, self.node)
            except wire.ProtocolError as error:
                self.counters.errors[f"decode:{error.code}"] += 1
                return
            if shown is not None:
                for sample in self.unseen:
                    sample.visible_s = now - sample.t_s
                self.unseen.clear()

    def on_message(self, message: wire.Message) -> None:
        kind = message.type
        if kind == "pong":
            entry = self.by_ping.get(message.seq)
            if entry is not None:
                entry[2] = message.server_time_s
        elif kind == "lock":
            for node in message.nodes:
                if message.held:
                    self.held[node] = message.user
                elif self.held.get(node) == message.user:
                    del self.held[node]
        elif kind in ("grab_granted", "grab_refused") and message.user == self.client_id:
            if message.seq == self.answer_seq and self.answer and not self.answer.done():
                self.answer.set_result(message)
        elif kind == "grab_ended" and message.user == self.client_id:
            self.node = None
        elif kind == "error":
            if message.code == "node_locked" and message.seq == self.answer_seq:
                return  # the companion of our grab_refused, counted there
            self.counters.errors[message.code] += 1
        elif kind == "stats":
            self.counters.stats_messages += 1

    def on_closed(self) -> None:
        if self.answer is not None and not self.answer.done():
            self.answer.cancel()

    async def _grab(self, node: int, deadline: float) -> bool:
        seq = self.next_seq()
        self.answer = asyncio.get_running_loop().create_future()
        self.answer_seq = seq
        await self.send(wire.Grab(seq=seq, node=node))
        self.counters.grabs_sent += 1
        try:
            answer = await asyncio.wait_for(self.answer, ANSWER_TIMEOUT_S)
        except (TimeoutError, asyncio.CancelledError):
            if self.connected:
                self.counters.errors["grab_unanswered"] += 1
            return False
        if answer.type == "grab_refused":
            self.counters.grabs_refused += 1
            return False
        self.counters.grabs_granted += 1
        self.node = answer.node
        return True

    async def _drag(self, stop: asyncio.Event, until: float) -> None:
        """Drag along the path until ``until`` (run clock) at ``drag_hz``, absolute schedule."""
        period = 1.0 / self.script.drag_hz
        rest = self.rest[self.node]
        phase = float(self.rng.uniform(0, 2 * np.pi))
        start = next_at = self.now()
        while not stop.is_set() and self.connected and self.node is not None:
            now = self.now()
            if now >= until:
                return
            target = rest + drag_offset(self.script, now - start, phase)
            drag = wire.encode_control(
                wire.Drag(seq=self.next_seq(), target_m=tuple(target.tolist()))
            )
            sent = self.now()  # t0: just before the drag goes to the socket
            await self.ws.send(drag)
            self.counters.messages_out += 1
            ping = self.next_seq()
            entry = [ping, sent, None]
            self.pending.append(entry)
            self.by_ping[ping] = entry
            await self.send(wire.Ping(seq=ping, time_s=max(entry[1], 0.0)))
            self.counters.drags_sent += 1
            self.counters.pings_sent += 1
            next_at += period
            delay = next_at - self.now()
            if delay < -period:  # fell behind (a busy client): skip, don't burst
                next_at, delay = self.now(), 0.0
            if delay > 0:
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(stop.wait(), delay)

    async def _release(self) -> None:
        if self.node is not None:
            await self.send(wire.Release(seq=self.next_seq()))
            self.counters.releases += 1
            self.node = None
        self.unseen.clear()

    async def _pause(self, stop: asyncio.Event, seconds: float) -> None:
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), max(seconds, 0.0))

    async def act(self, stop: asyncio.Event, deadline: float) -> None:
        nodes = grabbable_nodes(self.rest, self.triangle)
        if nodes.size == 0:
            self.counters.errors["no_grabbable_nodes"] += 1
            return
        script = self.script
        while not stop.is_set() and self.connected and self.now() < deadline:
            node, _aimed = choose_node(self.rng, nodes, self.held, self.client_id, script.conflict)
            if not await self._grab(node, deadline):
                await self._pause(stop, min(script.pause_s[0], deadline - self.now()))
                continue
            hold = float(self.rng.uniform(*script.hold_s))
            await self._drag(stop, min(self.now() + hold, deadline))
            if self.connected:
                await self._release()
            await self._pause(stop, min(float(self.rng.uniform(*script.pause_s)),
                                        deadline - self.now()))  # fmt: skip

    def finish(self) -> None:
        """At the end: drags whose reflecting frame never came are counted, not measured."""
        self.counters.drags_unmatched += len(self.pending)
        self.pending.clear()
        self.by_ping.clear()


def counters_dict(counters: Counters) -> dict:
    values = dict(counters.__dict__)
    values["errors"] = dict(counters.errors)
    return values
