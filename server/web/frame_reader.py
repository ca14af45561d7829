"""A connection's received messages read ahead and taken together: uvicorn's sans-I/O WebSocket
protocol without its read pause per message, and a receive of every message queued, which the
app reaches through the ASGI scope (docs/decisions/websocket-stack.md).

uvicorn's protocol pauses the socket's reading after every message it queues and resumes it
when the app has taken it: two ``epoll_ctl`` calls and the selector's Python per message
(docs/performance/server.md, issue 22). Here reading pauses only when the messages queued and
not yet taken reach ``read_ahead_bytes`` (the setting ``ws_read_ahead_bytes``), so a flood is
still held back by the kernel's buffers; and :meth:`FrameReading.receive_frames` hands the app
every queued event in one await, past Starlette's ``WebSocket`` (web.socket's receive loop).

``websockets``' generator parser was the costliest part of uvicorn's protocol: a whole, masked,
unfragmented text or binary frame no larger than the size limit, met where that parser waits
for a frame's first byte with nothing buffered, is read here instead (:meth:`data_received`);
anything else (a control frame, a fragment, a frame over the limit, one cut by the chunk's
end, a text that is not UTF-8) and all after it in the chunk go to the protocol as before,
which parses, checks (1009, 1007) and answers them (pings, closes).
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable

from websockets.frames import apply_mask
from websockets.protocol import State
from websockets.streams import StreamReader

#: The scope's extension under which a connection's :meth:`FrameReading.receive_frames` is.
RECEIVE_EXTENSION = "softroom.receive_frames"
#: The scope's extension under which the app sets (or clears, with None) a callable that takes a
#: received message in the read's own callback when no other waits before it, instead of its
#: queue: True when it took it (:meth:`FrameReading._queue`, web.socket's receive loop).
DELIVER_EXTENSION = "softroom.deliver_frames"
#: The scope's extension telling whether the connection's socket is gone (closed or lost), which
#: an app holding its reads cannot learn from its queue (web.socket's hold after a refusal).
GONE_EXTENSION = "softroom.socket_gone"

ReceiveFrames = Callable[[], Awaitable[list[dict]]]
Deliver = Callable[[dict], bool]

_FIN_TEXT, _FIN_BINARY, _MASKED = 0x81, 0x82, 0x80
#: Where ``websockets``' parser waits between frames (Protocol.parse): at a frame boundary.
_BETWEEN_FRAMES = StreamReader.at_eof.__code__


def _size(event: dict) -> int:
    data = event.get("text")
    if data is None:
        data = event.get("bytes")
    return 0 if data is None else len(data)


class FrameReading:
    """Mixed into uvicorn's ``WebSocketsSansIOProtocol`` (web.guard.protocols), whose state
    these are."""

    read_ahead_bytes: int  # set by web.guard.protocols
    transport: asyncio.Transport
    queue: asyncio.Queue
    frames: list[bytes]
    curr_msg_data_type: str
    close_sent: bool
    read_paused: bool
    scope: dict
    _queued_bytes = 0
    _clean = False
    _after_close = 0  # bytes received since the app's close
    _cut = False  # past the read-ahead after the close (:meth:`_past_close`)
    close_grace_s = 1.0  # web.guard.protocols sets ws_close_timeout_s
    _deliver: Deliver | None = None

    def handle_connect(self, event) -> None:
        super().handle_connect(event)  # type: ignore[misc]
        if getattr(self, "scope", None) is not None:  # accepted (a refused upgrade has none)
            self.scope["extensions"][RECEIVE_EXTENSION] = self.receive_frames
            self.scope["extensions"][GONE_EXTENSION] = self.transport.is_closing
            self.scope["extensions"][DELIVER_EXTENSION] = self._set_deliver

    def _set_deliver(self, deliver: Deliver | None) -> None:
        self._deliver = deliver

    def data_received(self, data: bytes) -> None:
        if self.close_sent and self._past_close(len(data)):
            return
        # After a chunk read here to its end, the protocol's parser has not moved: it still
        # waits between frames, so only a chunk after one it had needs the check.
        if not self.close_sent and (self._clean or self._between_frames()):
            data = self._read_frames(data)
        self._clean = not data
        if data:
            super().data_received(data)  # type: ignore[misc]

    def _past_close(self, size: int) -> bool:
        """Whether ``size`` more bytes after the app's close take the peer past
        ``read_ahead_bytes`` since, the connection then closed unparsed. uvicorn reads on until
        the peer's close reply, parsing and dropping every frame before it; a stormer held back
        (web.socket) has megabytes queued in the kernel by then, which cost the loop seconds
        of the protocol's parser per close (docs/decisions/stormer-reads-held.md). A peer that
        answers the close sends far less before its reply. Cut, the socket is closed
        ``close_grace_s`` later."""
        self._after_close += size
        if self._after_close <= self.read_ahead_bytes:
            return False
        if not self._cut:
            # Reading stops; the close frame goes out with a FIN after it, and the socket is
            # dropped a grace later: closed at once over unread data, the kernel's reset could
            # overtake the close frame (the peer saw 1006, not the close's code).
            self._cut = True
            self.transport.pause_reading()
            if self.transport.can_write_eof():
                self.transport.write_eof()
            asyncio.get_running_loop().call_later(self.close_grace_s, self.transport.close)
        return True

    def _between_frames(self) -> bool:
        """Whether the protocol's parser waits for a frame's first byte with nothing buffered,
        on an open connection without extensions or a fragmented message under way."""
        conn = self.conn  # type: ignore[attr-defined]
        if (
            conn.state is not State.OPEN
            or self.close_sent
            or conn.extensions
            or conn.current_size is not None
            or conn.reader.buffer
        ):
            return False
        parser = conn.parser
        while parser.gi_yieldfrom is not None:
            parser = parser.gi_yieldfrom
        return parser.gi_code is _BETWEEN_FRAMES

    def _read_frames(self, data: bytes) -> bytes:
        """Queue the simple frames at the head of ``data`` (module docstring); the rest, which
        starts at a frame boundary, is the protocol's."""
        conn = self.conn  # type: ignore[attr-defined]
        limits = [n for n in (conn.max_message_size, conn.max_fragment_size) if n is not None]
        limit = min(limits) if limits else None  # the protocol's own for a new message
        start, end = 0, len(data)
        while start + 6 <= end and not self.close_sent:
            first, second = data[start], data[start + 1]
            if (first != _FIN_TEXT and first != _FIN_BINARY) or not second & _MASKED:
                break
            size, mask_at = second & 0x7F, start + 2
            if size == 126:
                size, mask_at = int.from_bytes(data[start + 2 : start + 4]), start + 4
            elif size == 127:
                break
            stop = mask_at + 4 + size
            if stop > end or (limit is not None and size > limit):
                break
            payload = apply_mask(data[mask_at + 4 : stop], data[mask_at : mask_at + 4])
            if first == _FIN_TEXT:
                try:
                    event: dict = {"type": "websocket.receive", "text": payload.decode()}
                except UnicodeDecodeError:
                    break  # the protocol's 1007
            else:
                event = {"type": "websocket.receive", "bytes": payload}
            self._queue(event)
            start = stop
        return data[start:] if start else data

    def send_receive_event_to_app(self) -> None:
        """uvicorn's, but reading pauses only past ``read_ahead_bytes`` queued."""
        data = self.frames[0] if len(self.frames) == 1 else b"".join(self.frames)
        self.frames = []
        if self.close_sent:  # past the app's close: dropped, reading goes on (uvicorn's)
            return
        if self.curr_msg_data_type == "text":
            try:
                event: dict = {"type": "websocket.receive", "text": data.decode()}
            except UnicodeDecodeError:
                self.handle_invalid_utf8()
                return
        else:
            event = {"type": "websocket.receive", "bytes": data}
        self._queue(event)

    def _queue(self, event: dict) -> None:
        # Taken in this callback when none waits before it: no queue, no wake of the app's
        # task, no pass of the loop per message (docs/performance/server.md, session 35).
        deliver = self._deliver
        if deliver is not None and not self.queue.qsize() and deliver(event):
            return
        self.queue.put_nowait(event)
        self._queued_bytes += _size(event)
        if self._queued_bytes >= self.read_ahead_bytes and not self.read_paused:
            self.read_paused = True
            self.transport.pause_reading()

    def handle_invalid_utf8(self) -> None:
        """uvicorn's answer to a text frame that is not UTF-8: close 1007."""
        self.logger.exception("Invalid UTF-8 sequence received from client.")  # type: ignore[attr-defined]
        self.conn.send_close(1007)  # type: ignore[attr-defined]
        self.handle_parser_exception()  # type: ignore[attr-defined]

    async def receive(self) -> dict:
        """The ASGI receive (the join, Starlette's ``WebSocket``): one event."""
        event = await self.queue.get()
        self._taken([event])
        return event

    async def receive_frames(self) -> list[dict]:
        """Every event queued, in order, waiting for one when there is none."""
        queue = self.queue
        events = [] if queue.qsize() else [await queue.get()]
        while queue.qsize():
            events.append(queue.get_nowait())
        self._taken(events)
        return events

    def _taken(self, events: list[dict]) -> None:
        self._queued_bytes -= sum(_size(event) for event in events)
        if self.read_paused and self.queue.empty():
            self.read_paused = False
            self.transport.resume_reading()
