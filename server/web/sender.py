"""A connection's send side: its client's outbox to its socket, in one transport write per
client per pass of the event loop (docs/decisions/one-write-per-pass.md).

web.socket's ``Connection`` holds a :class:`Sender` while its client is joined. The client's
``on_ready`` schedules the sender's flush after the pass that filled the outbox, with the
other connections that pass filled, from one callback (:class:`_Flushes`); the flush writes
everything queued ahead of a close at once (web.frame_writer's extension). The sender's task
(:meth:`Sender.run`) takes what the flush refuses: a close, a full socket (it awaits the ASGI
send, which waits for the transport: flow control) and a server without the extension, one
message an await.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
import weakref

from starlette.websockets import WebSocket, WebSocketDisconnect

from rooms import Client
from rooms.clients import Close

from .frame_writer import FRAMES_EXTENSION

log = logging.getLogger("softroom.web")


class Sender:
    """One joined client's send side (module docstring): ``client``'s outbox to ``ws``.

    It holds no reference to the connection: the client holds its :meth:`on_ready` until
    the connection ends (docs/decisions/connections-freed.md)."""

    def __init__(self, ws: WebSocket, client: Client, metrics) -> None:
        self.ws, self.client, self.metrics = ws, client, metrics
        self._send_frames = ws.scope.get("extensions", {}).get(FRAMES_EXTENSION)
        self._flushes = _flushes(asyncio.get_running_loop())
        self._ready = asyncio.Event()
        self._flush_due = False
        self._task_waiting = False  # the task waits for the outbox: a flush may write

    def on_ready(self) -> None:
        """An item joined the outbox: written after this pass of the event loop, with what
        else the pass queued for this client, in one transport write (:meth:`_flush`)."""
        if not self._flush_due:
            self._flush_due = True
            self._flushes.add(self)

    def _flush(self) -> None:
        """The outbox up to a close, in one write when the task waits and the socket takes
        it; else the task's, which awaits the socket (flow control) and closes."""
        self._flush_due = False
        if not (self._task_waiting and self._write_batch()):
            self._ready.set()

    def _write_batch(self) -> bool:
        """Write what waits in the client's outbox ahead of a close in one transport write;
        False if there is none, a close is next, or the socket cannot take it now."""
        client, send_frames = self.client, self._send_frames
        # A close is the last item queued, and only after the client is closed.
        outbox = client.outbox
        items = list(outbox if client.closed is None else itertools.takewhile(_is_message, outbox))
        if send_frames is None or not items or not send_frames(items):
            return False
        client.written_all(items)
        return not client.outbox

    async def run(self) -> None:
        """The sender task: the outbox's items the flush left, up to the close."""
        client = self.client
        try:
            while True:
                item = client.next_item()
                while item is None:
                    self._ready.clear()
                    self._task_waiting = True
                    try:
                        await self._ready.wait()
                    finally:
                        self._task_waiting = False
                    item = client.next_item()
                if isinstance(item, Close):
                    self.metrics.closes.labels(code=str(item.code)).inc()
                    with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
                        await self.ws.close(code=item.code, reason=item.reason)
                    return
                if self._write_batch():
                    continue
                if client.next_item() is not item:
                    continue  # written in the batch; a close or a paused socket is next
                if isinstance(item, bytes):
                    await self.ws.send_bytes(item)
                else:
                    await self.ws.send_text(item)
                client.written(item)
        except (WebSocketDisconnect, RuntimeError, OSError):
            client.closed = client.closed or Close(1006, "gone")


class _Flushes:
    """The senders whose outboxes a pass of the event loop filled, flushed in the order they
    filled from one callback after it: one handle a pass, not one a connection
    (docs/decisions/one-write-per-pass.md)."""

    def __init__(self) -> None:
        self._due: list[Sender] = []  # no reference to the loop: the loop is its key

    def add(self, sender: Sender) -> None:
        if not self._due:
            asyncio.get_running_loop().call_soon(self._run)
        self._due.append(sender)

    def _run(self) -> None:
        due, self._due = self._due, []
        for sender in due:
            try:
                sender._flush()
            except Exception:  # one connection's failure must not keep the others' bytes
                log.exception("flush failed")


_FLUSHES: weakref.WeakKeyDictionary[asyncio.AbstractEventLoop, _Flushes] = (
    weakref.WeakKeyDictionary()
)


def _flushes(loop: asyncio.AbstractEventLoop) -> _Flushes:
    flushes = _FLUSHES.get(loop)
    if flushes is None:
        flushes = _FLUSHES[loop] = _Flushes()
    return flushes


def _is_message(item: str | bytes | Close) -> bool:
    return not isinstance(item, Close)
