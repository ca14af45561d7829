"""A connection's received messages read ahead and taken together: uvicorn's sans-I/O WebSocket
protocol without its read pause per message, and a receive of every message queued, which the
app reaches through the ASGI scope (docs/decisions/websocket-stack.md).

uvicorn's protocol pauses the socket's reading after every message it queues and resumes it
when the app has taken it: two ``epoll_ctl`` calls per message, ~8 % of the event loop's
samples with a room of 5 dragging (docs/performance/server.md, issue 22). Here reading pauses
only when the messages queued and not yet taken reach ``read_ahead_bytes`` (the setting
``ws_read_ahead_bytes``), so a flood is still held back by the kernel's buffers; and
:meth:`FrameReading.receive_frames` hands the app every queued event in one await, past
Starlette's ``WebSocket`` (web.socket's receive loop). Frames are parsed, checked (size, UTF-8)
and answered (pings, closes) by the protocol as before.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable

#: The scope's extension under which a connection's :meth:`FrameReading.receive_frames` is.
RECEIVE_EXTENSION = "softroom.receive_frames"

ReceiveFrames = Callable[[], Awaitable[list[dict]]]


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

    def handle_connect(self, event) -> None:
        super().handle_connect(event)  # type: ignore[misc]
        if getattr(self, "scope", None) is not None:  # accepted (a refused upgrade has none)
            self.scope["extensions"][RECEIVE_EXTENSION] = self.receive_frames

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
