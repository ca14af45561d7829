"""The WebSocket endpoint: adapts one connection to a :class:`rooms.Client` (SPEC §1, §9).

With web.sender, the only code that touches a socket. Two tasks per connection: the receiver
(here) decodes frames and hands requests to the room (a request over its rate refused by its
frame's head, before it is decoded: web.frame_head); the sender (web.sender) drains the
client's outbox, one transport write per pass. The join comes first, in the first message
(credentials never in the URL). Every bad frame is answered with its error code; abuse closes
the connection with its close code (SPEC §9.2):
* a binary frame from a client → 4000 (SPEC §9.2 lets a server close on the first);
* a text frame over ``max_text_bytes`` → error ``too_large``, close 4009;
* ``bad_frame_strikes`` undecodable frames in a row → 4000; too many rate-limited → 4000;
* no join in ``join_timeout_s`` → 4002; nothing for ``idle_timeout_s`` → 4008;
* more than ``max_messages_before_join`` messages before the join → 4000.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import re
import time
from collections.abc import Awaitable, Callable, Mapping
from typing import NamedTuple

from starlette.websockets import WebSocket, WebSocketDisconnect

import wire
from rooms import Client, JoinError, Room, RoomRegistry
from rooms.outputs import clip
from wire import CLOSE_CODES

from .access import Access
from .frame_head import request_head
from .frame_reader import DELIVER_EXTENSION, GONE_EXTENSION, RECEIVE_EXTENSION
from .join_gate import JoinGate
from .pass_budget import PassBudgets
from .sender import Sender
from .settings import Settings

log = logging.getLogger("softroom.web")
_NORMAL_CLOSES = (1000, 1001)


class Refusal(NamedTuple):
    """Why a frame's request is refused: the error's seq, code and detail, and the close
    (code name, reason) it earns, if any."""

    seq: int | None
    code: str
    detail: str
    close: tuple[str, str] | None


class Connection:
    """One WebSocket connection's session (SPEC §1.5)."""

    def __init__(
        self,
        ws: WebSocket,
        registry: RoomRegistry,
        settings: Settings,
        metrics,
        access: Access,
        guard=None,
        router=None,
        gate: JoinGate | None = None,
        passes: PassBudgets | None = None,
        sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
    ) -> None:
        self.ws, self.registry, self.settings, self.metrics = ws, registry, settings, metrics
        self.access = access
        self.router = router  # web.routing.Router: a room another worker serves (SPEC §1.7)
        self.guard = guard  # web.guard.ConnectionGuard: when the TCP connection was accepted
        self.gate = gate  # web.join_gate.JoinGate: the pace of joins into a room
        self.passes = passes  # web.pass_budget: joins and ends let through a few a pass
        self.sleep = sleep  # how a hold of the reads waits (a test's clock may drive it)
        self.bad_frames = 0

    async def run(self) -> None:
        await self.ws.accept()
        self.metrics.connections.inc()
        try:
            joined = await self._join()
            if joined is not None:
                await self._serve(*joined)
        except WebSocketDisconnect:
            pass
        except Exception:  # a bug must not take the server with it
            log.exception("connection failed")
            await self._close(CLOSE_CODES["protocol_error"], "internal error")

    # --- before the welcome ---------------------------------------------------------------------

    async def _join(self) -> tuple[Room, Client] | None:
        # SPEC §1.5: the join deadline runs from the TCP accept, not from the upgrade.
        peer = self.ws.scope.get("client")
        accepted = self.guard.accepted_at(peer) if self.guard is not None else None
        deadline = (accepted or time.monotonic()) + self.settings.join_timeout_s
        before_join = 0
        while True:
            remaining = deadline - time.monotonic()
            try:
                event = await asyncio.wait_for(self.ws.receive(), timeout=max(remaining, 0))
            except TimeoutError:
                await self._close(CLOSE_CODES["join_timeout"], "no join in time")
                return None
            message = await self._decode(event, None)
            if message is not None and not isinstance(message, wire.Join):
                # Unbounded, each would cost the loop a decode and an answer until the join
                # deadline (SPEC §1.5; undecodable frames have bad_frame_strikes).
                before_join += 1
                if before_join > self.settings.max_messages_before_join:
                    await self._close(CLOSE_CODES["protocol_error"],
                                      "too many messages before join")  # fmt: skip
                    return None
            if message is None:
                if self._gone:
                    return None
                continue
            if isinstance(message, wire.Ping):
                await self._send_direct(wire.Pong(seq=message.seq, time_s=message.time_s,
                                                  server_time_s=0.0))  # fmt: skip
                continue
            if not isinstance(message, wire.Join):
                await self._error_direct(getattr(message, "seq", None), "not_joined",
                                         "send join first")  # fmt: skip
                continue
            room = self.registry.get(message.room)
            try:
                moved = None if room or not self.router else await self.router.redirect(message)
                if moved is not None:
                    await self._send_direct(moved)
                    await self._close(CLOSE_CODES["moved"], "moved")
                    return None
                if room is None:
                    raise JoinError("unauthorised", "wrong credentials for this room and role",
                                    "unauthorised")  # fmt: skip
                # Off the event loop, but over SQLite, whose reads cost less than the hop to a
                # thread and back (web.access: admits_in_line).
                if self.access.admits_in_line:
                    admission = self.access.admit(message.room, message.role, message.credentials)
                else:
                    admission = await asyncio.to_thread(
                        self.access.admit, message.room, message.role, message.credentials
                    )
                if not await self._turn(room, deadline):
                    return None
                joined = room, room.join(message, admission)
                if self.guard is not None:
                    self.guard.mark_joined(peer)
                return joined
            except JoinError as refused:
                versions = (
                    tuple(wire.SUPPORTED_VERSIONS)
                    if refused.code == "unsupported_version"
                    else None
                )
                await self._send_direct(wire.Error(seq=message.seq, code=refused.code,
                                                   message=refused.message,
                                                   supported_versions=versions))  # fmt: skip
                await self._close(refused.close_code, refused.code)
                return None

    async def _turn(self, room: Room, deadline: float) -> bool:
        """Wait for this join's turn into ``room`` (web.join_gate); False, closed 4002, when
        it would come after the join deadline."""
        if self.gate is None:
            return True
        wait = self.gate.wait_s(room.id, limit_s=deadline - time.monotonic())
        if wait is None:
            await self._close(CLOSE_CODES["join_timeout"], "too many joins into this room now")
            return False
        if wait > 0:
            await asyncio.sleep(wait)
        if self.passes is not None:  # its welcome and snapshot made in a pass with few others
            await self.passes.joins.turn()
        return True

    # --- after the welcome ----------------------------------------------------------------------

    async def _serve(self, room: Room, client: Client) -> None:
        self.client = client
        # The send side: one transport write per client per pass (web.sender).
        self.sender = Sender(self.ws, client, self.metrics)
        client.on_ready, client.on_close = self.sender.on_ready, self._interrupt
        sending = asyncio.create_task(self.sender.run())
        reason = "dropped"
        try:
            reason = await self._receive_loop(room, client)
        finally:
            try:
                if self.passes is not None:  # a class leaving at once ends a few a pass
                    await self.passes.ends.turn()
            finally:  # cancelled while it waited (the server stopping), it still leaves
                room.leave(client, reason)
                if not client.closed:
                    client.close("room_closed" if room.closed else "protocol_error", "bye")
            with contextlib.suppress(TimeoutError, asyncio.CancelledError, Exception):
                await asyncio.wait_for(sending, timeout=2.0)
            sending.cancel()
            # The client (the room may hold it a while: resume) no longer holds this connection,
            # so its objects are freed as it ends (docs/decisions/connections-freed.md).
            client.on_ready = client.on_close = _nothing

    async def _receive_loop(self, room: Room, client: Client) -> str:
        """Requests to the room until the connection ends; "left" for a clean close.

        A wake-up costs one await of the socket's receive and takes every message queued
        (web.frame_reader's extension; Starlette's receive, one message, without it): the room
        closing the client (too slow, removed, idle) interrupts that await (:meth:`_interrupt`),
        and one timer per connection keeps the idle timeout, re-armed from the last frame when
        it fires (docs/performance/server.md, issue 22).

        While this task waits with nothing queued, the frame reader hands it each message in
        its read's callback instead (:meth:`_deliver`, web.frame_reader's extension): the same
        requests in the same order, without the queue, a wake of this task and a pass of the
        loop per message.

        After a request refused for rate, the next is not taken until its tokens are back
        (:meth:`_hold`): meanwhile the frame reader's queue fills and pauses the socket, so a
        stormer is held back by TCP instead of read and refused at its own rate (SPEC §6.14,
        docs/decisions/stormer-reads-held.md). A hold that a delivered request started is
        waited here when the next message comes (the reader queues it): it ends when the
        tokens are back, as it would have from the refusal.
        """
        loop = asyncio.get_running_loop()
        task = asyncio.current_task()
        assert task is not None  # a coroutine of the app's task
        self._task, self._receiving, self._interrupted = task, False, False
        self._waiting = False  # awaiting the next messages (not held): delivery may take them
        self._last_frame = loop.time()
        self._idle_timer = loop.call_later(self.settings.idle_timeout_s, self._idle_check)
        extensions = self.ws.scope.get("extensions", {})
        receive = extensions.get(RECEIVE_EXTENSION, self._receive_one)
        set_deliver = extensions.get(DELIVER_EXTENSION)
        if set_deliver is not None:
            self._now = loop.time
            set_deliver(lambda event: self._deliver(room, client, event))
        strikes = client.rate_strikes
        try:
            while not client.closed:
                self._receiving = self._waiting = True
                try:
                    events = await receive()
                except asyncio.CancelledError:
                    if not self._interrupted:
                        raise  # not ours: the server is stopping
                    self._task.uncancel()
                    return "dropped"  # closed by the room (removed, too slow, idle, …)
                finally:
                    self._receiving = self._waiting = False
                self._last_frame = loop.time()
                if strikes.holding and not client.closed:  # started by a delivered request
                    held_s = strikes.held_s(room.clock())
                    if held_s > 0 and not await self._hold(held_s):
                        return "dropped"
                for event in events:
                    if event["type"] == "websocket.disconnect":
                        return "left" if event.get("code", 1000) in _NORMAL_CLOSES else "dropped"
                    if client.closed:
                        break  # the rest is not read, as a closed client's next frame was not
                    self._request(room, client, event)
                    if strikes.holding and not client.closed:
                        held_s = strikes.held_s(room.clock())
                        if held_s > 0 and not await self._hold(held_s):
                            return "dropped"
            return "dropped"
        finally:
            if set_deliver is not None:
                set_deliver(None)
            self._idle_timer.cancel()

    def _deliver(self, room: Room, client: Client, event: Mapping) -> bool:
        """Take ``event``, a received message, now (True), as the receive loop would when it
        took it next; False (the reader queues it for the loop) unless the loop waits for its
        next messages, the client is open and no hold is to be waited first."""
        if not self._waiting or client.closed or client.rate_strikes.holding:
            return False
        self._last_frame = self._now()
        try:
            self._request(room, client, event)
        except Exception:  # a bug must not take the reader's callback with it (Connection.run)
            log.exception("connection failed")
            client.close("protocol_error", "internal error")
        return True

    async def _hold(self, seconds: float) -> bool:
        """Wait ``seconds`` before the connection's next request; False if the room closed the
        client meanwhile (:meth:`_interrupt`) or its socket is gone: the requests already read
        behind the hold are then dropped, not applied for a client that is no longer there (its
        disconnect waits behind them in the reader's queue). Held, it is not idle."""
        self._receiving = True
        try:
            await self.sleep(seconds)
        except asyncio.CancelledError:
            if not self._interrupted:
                raise  # not ours: the server is stopping
            self._task.uncancel()
            return False
        finally:
            self._receiving = False
        gone = self.ws.scope.get("extensions", {}).get(GONE_EXTENSION)
        if gone is not None and gone():
            return False
        self._last_frame = asyncio.get_running_loop().time()
        return True

    async def _receive_one(self) -> list[Mapping]:
        return [await self.ws.receive()]

    def _request(self, room: Room, client: Client, event: Mapping) -> None:
        """A joined client's message (never a disconnect) to the room, or its answer."""
        head = self._head(event)
        if head is not None and room.refused_for_rate(client, *head):
            return  # refused by its head, undecoded (web.frame_head)
        message = self._read(event, client)
        if message is not None:
            room.submit(client, message, checked=head is not None and head[0] == message.type)

    def _head(self, event: Mapping) -> tuple[str, int] | None:
        """The request's type and seq from its frame's head, for a text short enough that its
        size needs no counting (a longer one takes the decoder's checks, 4009 included)."""
        text = event.get("text")
        if text is None or 4 * len(text) > self.settings.max_text_bytes:
            return None
        return request_head(text)

    def _interrupt(self) -> None:
        """The client was closed: stop waiting for its next frame (its close is queued)."""
        if self._receiving and not self._interrupted:
            self._interrupted = True
            self._task.cancel()

    def _idle_check(self) -> None:
        idle_s = self.settings.idle_timeout_s
        quiet_s = asyncio.get_running_loop().time() - self._last_frame
        if quiet_s < idle_s:
            self._idle_timer = asyncio.get_running_loop().call_later(
                idle_s - quiet_s, self._idle_check
            )
        elif not self.client.closed:
            self.client.close("idle_timeout", f"nothing for {idle_s:g} s")

    # --- frames ---------------------------------------------------------------------------------

    _gone = False

    async def _decode(self, event: Mapping, client: Client | None) -> wire.Message | None:
        """The request in a frame before the join, or None after answering (or closing for) a
        bad one."""
        if event["type"] == "websocket.disconnect":
            self._gone = True
            return None
        parsed = self._parse(event.get("text"))
        if isinstance(parsed, Refusal):
            await self._refuse(client, parsed.seq, parsed.code, parsed.detail)
            if parsed.close is not None:
                await self._abuse(client, *parsed.close)
            return None
        return parsed

    def _read(self, event: Mapping, client: Client) -> wire.Message | None:
        """A joined client's request, or None after answering (or closing for) a bad one: its
        answers and closes go through the client's outbox, so without an await
        (:meth:`_deliver` calls it in a callback)."""
        parsed = self._parse(event.get("text"))
        if isinstance(parsed, Refusal):
            self._refused(client, parsed.seq, parsed.code, parsed.detail)
            if parsed.close is not None:
                client.close(*parsed.close)
            return None
        return parsed

    def _parse(self, text: str | None) -> wire.Message | Refusal:
        """The request in a frame's text (None: a binary frame), or why it is refused."""
        if text is None:
            return Refusal(None, "bad_json", "binary frames are not requests",
                           ("protocol_error", "binary frame from a client"))  # fmt: skip
        # UTF-8 takes at most 4 bytes a character: only a long text needs counting.
        limit = self.settings.max_text_bytes
        size = len(text.encode("utf-8", "surrogatepass")) if 4 * len(text) > limit else 0
        if size > limit:
            return Refusal(None, "too_large", f"{size} bytes, at most {limit}",
                           ("message_too_big", f"text frame over {limit} bytes"))  # fmt: skip
        ack = _CANONICAL_ACK.fullmatch(text)
        if ack is not None:
            seq, frame = int(ack[1]), int(ack[2])
            if seq <= _MAX_SEQ and 1 <= frame <= _MAX_SEQ:
                self.bad_frames = 0
                return wire.Ack(seq=seq, frame=frame)
        try:
            message = wire.decode_control(text, sender="client")
        except wire.ProtocolError as error:
            self.bad_frames += 1
            struck = self.bad_frames > self.settings.room.bad_frame_strikes
            close = ("protocol_error", "too many bad frames") if struck else None
            return Refusal(error.seq, error.code, error.detail, close)
        self.bad_frames = 0
        return message

    def _refused(self, client: Client, seq, code: str, message: str) -> None:
        self.metrics.errors.labels(code=code).inc()
        client.send_message(wire.Error(seq=seq, code=code, message=clip(message)))

    async def _refuse(self, client, seq, code: str, message: str) -> None:
        self.metrics.errors.labels(code=code).inc()
        if client is not None:
            client.send_message(wire.Error(seq=seq, code=code, message=clip(message)))
        else:
            await self._error_direct(seq, code, message)

    async def _abuse(self, client, name: str, reason: str) -> None:
        if client is not None:
            client.close(name, reason)
        else:
            await self._close(CLOSE_CODES[name], reason)
            self._gone = True

    async def _error_direct(self, seq, code: str, message: str) -> None:
        await self._send_direct(wire.Error(seq=seq, code=code, message=clip(message)))

    async def _send_direct(self, message: wire.Message) -> None:
        with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
            await self.ws.send_text(wire.encode_control(message))

    async def _close(self, code: int, reason: str) -> None:
        with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
            await self.ws.close(code=code, reason=reason)


#: An ack as every client encodes it (SPEC §4.1's canonical form), the commonest message, read
#: without the full decoder (docs/decisions/watcher-acks.md). Anything else, a valid ack in
#: another form included, takes the full decoder, which gives the same message for each.
_CANONICAL_ACK = re.compile(r'\{"type":"ack","seq":(0|[1-9][0-9]{0,9}),"frame":([1-9][0-9]{0,9})\}')
_MAX_SEQ = int(wire.LIMITS["max_seq"])


def _nothing() -> None:
    pass
