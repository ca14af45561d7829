"""web.sender: what a pass of the event loop queues for a client goes out in one transport
write after it (a full socket's through the sender task's sends, one by one; a close after the
messages before it), and the senders a pass filled are flushed from one callback
(docs/decisions/one-write-per-pass.md)."""

import asyncio
import gc
import weakref

import wire
from rooms import Client
from rooms.config import RoomConfig
from web import sender as sender_module
from web.frame_writer import FRAMES_EXTENSION
from web.metrics import Metrics
from web.sender import Sender


class _Sender:
    def __init__(self, name: str, flushed: list[str], fails: bool = False) -> None:
        self.name, self.flushed, self.fails = name, flushed, fails

    def _flush(self) -> None:
        self.flushed.append(self.name)
        if self.fails:
            raise RuntimeError("gone")


async def test_a_pass_flushes_its_connections_in_order_from_one_callback():
    loop = asyncio.get_running_loop()
    flushes, flushed, handles = sender_module._flushes(loop), [], []
    assert sender_module._flushes(loop) is flushes  # one a loop
    real = loop.call_soon

    def counted(callback, *args, **kwargs):
        handles.append(callback)
        return real(callback, *args, **kwargs)

    loop.call_soon = counted  # type: ignore[method-assign]
    try:
        for name in ("ana", "ben", "cy"):
            flushes.add(_Sender(name, flushed, fails=name == "ana"))
        assert flushed == [] and handles.count(flushes._run) == 1  # after the pass, once
        await asyncio.sleep(0)
        assert flushed == ["ana", "ben", "cy"]  # one failing does not keep the others'
        flushes.add(_Sender("dee", flushed))  # the next pass: a callback of its own
        await asyncio.sleep(0)
        assert flushed[-1] == "dee" and handles.count(flushes._run) == 2
    finally:
        del loop.call_soon


def test_a_closed_loop_is_not_kept_by_its_flushes():
    loop = asyncio.new_event_loop()
    sender_module._flushes(loop)
    gone = weakref.ref(loop)
    loop.close()
    del loop
    gc.collect()
    assert gone() is None


class _Socket:
    """What a sender uses of a Starlette WebSocket: web.frame_writer's extension (one call a
    transport write; it refuses, writing nothing, while ``full``), and the ASGI sends and
    close it falls back on."""

    def __init__(self) -> None:
        self.writes: list[list[str | bytes]] = []  # each transport write's messages
        self.sent: list[str | bytes] = []  # the ASGI sends, one a message
        self.closed: tuple[int, str] | None = None
        self.full = False
        self.scope = {"extensions": {FRAMES_EXTENSION: self._send_frames}}

    def _send_frames(self, items) -> bool:
        if self.full:
            return False
        self.writes.append(list(items))
        return True

    async def send_text(self, text: str) -> None:
        self.sent.append(text)

    async def send_bytes(self, data: bytes) -> None:
        self.sent.append(data)

    async def close(self, code: int, reason: str) -> None:
        self.closed = (code, reason)


def _pong(seq: int) -> wire.Pong:
    return wire.Pong(seq=seq, time_s=0.0, server_time_s=0.0)


def _seqs(texts) -> list[int]:
    return [wire.decode_control(text, "server").seq for text in texts]


async def _sending() -> tuple[_Socket, Client, Metrics, asyncio.Task]:
    """A joined client's sender on a socket, its task waiting for the outbox."""
    ws, metrics = _Socket(), Metrics(None)
    client = Client(1, "ana", "trainee", RoomConfig(), 8, 0.0, clock=lambda: 0.0)
    sender = Sender(ws, client, metrics)  # type: ignore[arg-type]
    client.on_ready = sender.on_ready
    task = asyncio.create_task(sender.run())
    await asyncio.sleep(0)
    return ws, client, metrics, task


async def test_what_a_pass_queues_goes_out_in_one_write_after_it():
    ws, client, _, task = await _sending()
    for seq in (1, 2, 3):
        client.send_message(_pong(seq))
    assert ws.writes == []  # after the pass, not as each is queued
    await asyncio.sleep(0)
    assert [_seqs(write) for write in ws.writes] == [[1, 2, 3]] and not client.outbox
    client.send_message(_pong(4))  # the next pass: a write of its own
    await asyncio.sleep(0)
    assert [_seqs(write) for write in ws.writes] == [[1, 2, 3], [4]] and ws.sent == []
    task.cancel()


async def test_a_full_socket_takes_the_sender_tasks_sends_one_by_one():
    ws, client, _, task = await _sending()
    ws.full = True
    for seq in (1, 2):
        client.send_message(_pong(seq))
    for _ in range(3):
        await asyncio.sleep(0)
    assert ws.writes == [] and _seqs(ws.sent) == [1, 2] and not client.outbox
    assert client.bytes_sent == sum(len(text) for text in ws.sent)
    task.cancel()


async def test_the_messages_before_a_close_go_out_in_one_write_then_the_close():
    ws, client, metrics, task = await _sending()
    for seq in (1, 2):
        client.send_message(_pong(seq))
    client.close("room_closed", "bye")
    for _ in range(3):
        await asyncio.sleep(0)
    assert [_seqs(write) for write in ws.writes] == [[1, 2]] and ws.sent == []
    code = wire.CLOSE_CODES["room_closed"]
    assert ws.closed == (code, "bye") and task.done()
    assert metrics.closes.labels(code=str(code))._value.get() == 1
