"""A connection's messages read ahead and taken together (web.frame_reader): the guard's real
uvicorn protocol on a real socket, a ``websockets`` client on the other end."""

import asyncio
import socket

from uvicorn.config import Config
from uvicorn.server import ServerState
from websockets.client import ClientProtocol
from websockets.frames import Frame, Opcode
from websockets.uri import parse_uri

from web.frame_reader import DELIVER_EXTENSION, RECEIVE_EXTENSION
from web.guard import ConnectionGuard, protocols
from web.settings import Settings


class _Connection:
    """The guard's WebSocket protocol on one end of a socket pair, with an app that accepts and
    hands the test its scope; a client protocol on the other end."""

    def __init__(self, read_ahead_bytes: int = 1 << 16, max_size: int = 1 << 20) -> None:
        self.scope: asyncio.Future = asyncio.get_running_loop().create_future()
        self.done = asyncio.Event()
        config = Config(app=self._app, lifespan="off", interface="asgi3", ws_max_size=max_size,
                        ws_per_message_deflate=False)  # fmt: skip
        config.load()
        guard = ConnectionGuard(Settings(ws_read_ahead_bytes=read_ahead_bytes))
        self.protocol = protocols(guard)["ws"](config=config, server_state=ServerState(),
                                               app_state={})  # fmt: skip
        self.client = ClientProtocol(parse_uri("ws://localhost/ws"))

    async def _app(self, scope, receive, send) -> None:
        await receive()  # websocket.connect
        await send({"type": "websocket.accept"})
        self.scope.set_result(scope)
        await self.done.wait()

    async def open(self) -> dict:
        loop = asyncio.get_running_loop()
        ours, self.theirs = socket.socketpair()
        self.theirs.setblocking(False)
        await loop.connect_accepted_socket(lambda: self.protocol, ours)
        self.client.send_request(self.client.connect())
        await self._flush()
        while self.client.handshake_exc is None and not self.client.events_received():
            self.client.receive_data(await loop.sock_recv(self.theirs, 65536))
        return await asyncio.wait_for(self.scope, 10)

    async def send_texts(self, texts: list[str]) -> None:
        for text in texts:
            self.client.send_text(text.encode())
        await self._flush()  # one write: the server reads them in one chunk or several

    async def events_until(self, count: int) -> list[dict]:
        events = []
        receive_frames = (await self.scope)["extensions"][RECEIVE_EXTENSION]
        async with asyncio.timeout(10):
            while len(events) < count:
                events += await receive_frames()
        return events

    async def close_code(self) -> int:
        loop = asyncio.get_running_loop()
        async with asyncio.timeout(10):
            while self.client.close_rcvd is None:
                self.client.receive_data(await loop.sock_recv(self.theirs, 4096))
        return self.client.close_rcvd.code

    async def _flush(self) -> None:
        await asyncio.get_running_loop().sock_sendall(
            self.theirs, b"".join(self.client.data_to_send())
        )

    def close(self) -> None:
        self.done.set()
        self.protocol.transport.close()
        self.theirs.close()


async def _until(condition) -> None:
    async with asyncio.timeout(10):
        while not condition():
            await asyncio.sleep(0)


async def test_messages_are_taken_together_and_reading_goes_on_while_few_are_queued():
    connection = _Connection(read_ahead_bytes=1 << 16)
    scope = await connection.open()
    receive_frames = scope["extensions"][RECEIVE_EXTENSION]
    texts = ['{"type":"ping","seq":1}', '{"type":"ack","seq":2,"frame":1}', "é" * 3]
    await connection.send_texts(texts)
    await _until(lambda: connection.protocol.queue.qsize() == 3)
    assert connection.protocol.transport.is_reading()  # no pause per message
    events = await receive_frames()
    assert [event["text"] for event in events] == texts
    assert connection.protocol.transport.is_reading()
    connection.close()


async def test_a_delivery_takes_messages_in_the_reads_callback_while_none_is_queued():
    connection = _Connection(read_ahead_bytes=1 << 16)
    scope = await connection.open()
    receive_frames = scope["extensions"][RECEIVE_EXTENSION]
    taken, refuse = [], {"b"}

    def deliver(event):  # in data_received: the queue is left alone when it takes one
        if event["text"] in refuse:
            return False
        taken.append((event["text"], connection.protocol.queue.qsize()))
        return True

    scope["extensions"][DELIVER_EXTENSION](deliver)
    await connection.send_texts(["a", "é" * 3])
    await _until(lambda: len(taken) == 2)
    assert taken == [("a", 0), ("é" * 3, 0)] and connection.protocol.queue.empty()
    # One it refuses is queued, and the messages after it queue behind it, in order.
    await connection.send_texts(["b", "c", "d"])
    await _until(lambda: connection.protocol.queue.qsize() == 3)
    assert [event["text"] for event in await receive_frames()] == ["b", "c", "d"]
    assert len(taken) == 2
    scope["extensions"][DELIVER_EXTENSION](None)  # cleared: every message is queued again
    await connection.send_texts(["e"])
    assert [event["text"] for event in await receive_frames()] == ["e"]
    assert len(taken) == 2
    connection.close()


async def test_reading_pauses_past_the_read_ahead_and_resumes_when_taken():
    connection = _Connection(read_ahead_bytes=30)
    scope = await connection.open()
    receive_frames = scope["extensions"][RECEIVE_EXTENSION]
    texts = ["a" * 20, "b" * 20, "c" * 5]
    await connection.send_texts(texts)
    await _until(lambda: not connection.protocol.transport.is_reading())
    assert connection.protocol.queue.qsize() >= 2  # paused at the second: 40 ≥ 30
    taken = []
    while len(taken) < 3:
        taken += [event["text"] for event in await receive_frames()]
    assert taken == texts
    assert connection.protocol.transport.is_reading()
    connection.close()


async def test_a_close_from_the_client_arrives_after_its_messages():
    connection = _Connection(read_ahead_bytes=1 << 16)
    scope = await connection.open()
    receive_frames = scope["extensions"][RECEIVE_EXTENSION]
    connection.client.send_text(b"last")
    connection.client.send_close(1000)
    await connection._flush()
    events = []
    while not events or events[-1]["type"] != "websocket.disconnect":
        events += await receive_frames()
    assert [event.get("text") for event in events[:-1]] == ["last"]
    assert events[-1]["code"] == 1000
    while not connection.client.close_rcvd:  # the protocol answered the close
        connection.client.receive_data(await asyncio.get_running_loop().sock_recv(
            connection.theirs, 4096))  # fmt: skip
    assert [f.opcode for f in connection.client.events_received()][-1] == Opcode.CLOSE
    connection.close()


async def test_a_frame_cut_by_the_chunks_end_is_read_whole_and_the_frames_after_it_too():
    connection = _Connection()
    await connection.open()
    connection.client.send_text(b'{"type":"ping","seq":1}')
    first = b"".join(connection.client.data_to_send())
    loop = asyncio.get_running_loop()
    await loop.sock_sendall(connection.theirs, first[:3])
    await _until(lambda: connection.protocol.conn.reader.buffer)  # the protocol holds the cut
    connection.client.send_text(b"after")
    await loop.sock_sendall(
        connection.theirs, first[3:] + b"".join(connection.client.data_to_send())
    )
    await connection.send_texts(["last"])
    events = await connection.events_until(3)
    assert [event["text"] for event in events] == ['{"type":"ping","seq":1}', "after", "last"]
    connection.close()


async def test_a_ping_and_a_fragmented_message_between_texts_are_the_protocols():
    connection = _Connection()
    await connection.open()
    connection.client.send_text(b"one")
    connection.client.send_ping(b"p")
    connection.client.send_frame(Frame(Opcode.TEXT, b"tw", fin=False))
    connection.client.send_frame(Frame(Opcode.CONT, b"o", fin=True))
    connection.client.send_binary(b"\x01three")
    await connection._flush()
    events = await connection.events_until(3)
    assert [event.get("text", event.get("bytes")) for event in events] == ["one", "two",
                                                                          b"\x01three"]  # fmt: skip
    loop = asyncio.get_running_loop()
    async with asyncio.timeout(10):
        frames = []
        while not frames:
            connection.client.receive_data(await loop.sock_recv(connection.theirs, 4096))
            frames = connection.client.events_received()
    assert (frames[0].opcode, frames[0].data) == (Opcode.PONG, b"p")
    connection.close()


async def test_a_frame_over_the_size_limit_closes_1009_and_bad_utf8_closes_1007():
    big = _Connection(max_size=64)
    await big.open()
    await big.send_texts(["small", "x" * 65])
    events = await big.events_until(2)
    assert events[0]["text"] == "small" and events[1]["type"] == "websocket.disconnect"
    assert await big.close_code() == 1009
    big.close()
    bad = _Connection()
    await bad.open()
    bad.client.send_text(b"fine")
    bad.client.send_frame(Frame(Opcode.TEXT, b"\xff\xfe"))
    await bad._flush()
    events = await bad.events_until(2)
    assert events[0]["text"] == "fine" and events[1]["type"] == "websocket.disconnect"
    assert await bad.close_code() == 1007
    bad.close()


async def _app_closes(connection: _Connection) -> None:
    await connection.open()
    connection.protocol.close_timeout = 3600.0  # uvicorn's own end of the wait: not this test's
    await connection.protocol.send({"type": "websocket.close", "code": 4000, "reason": "rate"})


async def test_a_peer_that_sends_on_past_the_apps_close_is_cut_unparsed_after_the_read_ahead():
    # uvicorn reads on until the peer's close reply, parsing every frame before it: a stormer
    # held back had megabytes queued by then (docs/decisions/stormer-reads-held.md).
    connection = _Connection(read_ahead_bytes=1 << 12)
    await _app_closes(connection)
    await connection.send_texts(['{"type":"ping","seq":1}'] * 1000)  # ~30 KB, no close reply
    assert await connection.close_code() == 4000  # the close frame reaches it, then a FIN
    await _until(connection.protocol.transport.is_closing)  # before: open until the reply
    assert connection.protocol.conn.close_rcvd is None
    connection.close()


async def test_a_peer_that_answers_the_apps_close_ends_the_handshake():
    connection = _Connection(read_ahead_bytes=1 << 12)
    await _app_closes(connection)
    connection.client.send_text(b'{"type":"ack","seq":1,"frame":1}')  # in flight before it
    connection.client.send_close(4000)
    await connection._flush()
    await _until(connection.protocol.transport.is_closing)
    assert connection.protocol.conn.close_rcvd.code == 4000
    connection.close()
