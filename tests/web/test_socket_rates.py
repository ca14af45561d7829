"""web.socket's receive side under a request storm: after a request refused for rate, the
connection's next request waits until its tokens are back, so a stormer is held back by its own
socket instead of being read and refused at its own rate (SPEC §6.14; docs/decisions/
stormer-reads-held.md). The guard's real uvicorn protocol on a real socket pair, a real room on
a fake clock that the connection's holds advance (the test lets each go)."""

import asyncio
import socket
import sys
from pathlib import Path

from starlette.websockets import WebSocket
from uvicorn.config import Config
from uvicorn.server import ServerState
from websockets.client import ClientProtocol
from websockets.uri import parse_uri

import wire
from web.guard import ConnectionGuard, protocols
from web.settings import Settings
from web.socket import Connection

sys.path.insert(0, str(Path(__file__).parents[1] / "rooms"))
from driver import FakeClock, drain, join, make_room

PINGS = 100_000  # about 4 MB: far more than the read-ahead and the kernel's buffers hold


def _masked_text(text: str) -> bytes:
    """A client's text frame with a zero mask (what it masks with is the client's choice)."""
    payload = text.encode()
    assert len(payload) < 126
    return bytes([0x81, 0x80 | len(payload)]) + bytes(4) + payload


class _Socket:
    """The guard's WebSocket protocol on one end of a socket pair, its app a Starlette
    WebSocket accepted and handed to the test; the other end a client's."""

    def __init__(self) -> None:
        self.ws: asyncio.Future = asyncio.get_running_loop().create_future()
        self.done = asyncio.Event()
        config = Config(app=self._app, lifespan="off", interface="asgi3",
                        ws_per_message_deflate=False)  # fmt: skip
        config.load()
        self.protocol = protocols(ConnectionGuard(Settings()))["ws"](
            config=config, server_state=ServerState(), app_state={}
        )
        self.client = ClientProtocol(parse_uri("ws://localhost/ws"))

    async def _app(self, scope, receive, send) -> None:
        ws = WebSocket(scope, receive, send)
        await ws.accept()
        self.ws.set_result(ws)
        await self.done.wait()

    async def open(self) -> WebSocket:
        loop = asyncio.get_running_loop()
        ours, self.theirs = socket.socketpair()
        self.theirs.setblocking(False)
        await loop.connect_accepted_socket(lambda: self.protocol, ours)
        self.client.send_request(self.client.connect())
        await loop.sock_sendall(self.theirs, b"".join(self.client.data_to_send()))
        while self.client.handshake_exc is None and not self.client.events_received():
            self.client.receive_data(await loop.sock_recv(self.theirs, 65536))
        return await asyncio.wait_for(self.ws, 10)

    def close(self) -> None:
        self.done.set()
        self.protocol.transport.close()
        self.theirs.close()


class _Holds:
    """The connection's ``sleep``: each hold waits until the test lets it go, then moves the
    room's clock on by its seconds."""

    def __init__(self, clock: FakeClock) -> None:
        self.clock, self.count = clock, 0
        self.let_go = asyncio.Event()

    async def __call__(self, seconds: float) -> None:
        self.count += 1
        await self.let_go.wait()
        self.clock.now += seconds


async def _until(condition) -> None:
    async with asyncio.timeout(10):
        while not condition():
            await asyncio.sleep(0)


def _refusals(client) -> int:
    texts = [item for item in drain(client) if getattr(item, "type", None) == "error"]
    assert all(error.code == "rate_limited" for error in texts)
    return len(texts)


async def _held_storm(pings: int, **rates):
    """A room on a fake clock, a stormer joined to it over the guard's socket, the connection
    with its holds, and ``pings`` pings as the stormer's bytes."""
    clock = FakeClock()
    room = make_room(clock, ping_rate_per_s=125, ping_burst=5, **rates)
    storm = join(room, "storm")
    drain(storm)
    pair = _Socket()
    ws = await pair.open()
    holds = _Holds(clock)
    connection = Connection(ws, None, Settings(), None, None, sleep=holds)
    flood = b"".join(_masked_text(f'{{"type":"ping","seq":{k},"time_s":0.0}}')
                     for k in range(1, pings + 1))  # fmt: skip
    return room, storm, pair, holds, connection, flood


async def test_a_ping_storm_is_held_back_by_its_socket_and_read_at_its_rates():
    room, storm, pair, holds, connection, flood = await _held_storm(PINGS, rate_strikes=200)
    loop = asyncio.get_running_loop()
    sending = asyncio.create_task(loop.sock_sendall(pair.theirs, flood))
    receiving = asyncio.create_task(connection._receive_loop(room, storm))

    # The burst passes, the next ping is refused and answered, and then nothing more is read:
    # the reader's queue fills, the socket pauses and the flood waits in the kernel's buffers.
    await _until(lambda: holds.count or storm.closed)
    await _until(lambda: not pair.protocol.transport.is_reading())
    assert storm.closed is None and holds.count == 1
    assert room.stats.errors["rate_limited"] == 1 and _refusals(storm) == 1
    assert not sending.done()

    # Let each hold go: a ping passes with each token that comes back, the next is refused;
    # the strikes still close it (4000) once more than 200 fall within the window.
    holds.let_go.set()
    await _until(lambda: storm.closed is not None)
    assert storm.closed.code == wire.CLOSE_CODES["protocol_error"]
    assert room.stats.errors["rate_limited"] == 201 and holds.count == 200
    assert _refusals(storm) == 199  # answered: 200 in all, the 201st closed it
    assert await asyncio.wait_for(receiving, 10) == "dropped"
    passed = sum(1 for entry in room.inbox if isinstance(entry[2].message, wire.Ping))
    assert passed == 5 + 200  # the burst, then one a token
    assert not sending.done()  # most of the flood was never read
    sending.cancel()
    pair.close()


async def test_a_held_connection_whose_socket_is_lost_applies_nothing_more():
    # Its disconnect waits behind the requests already read; applied at its rates, a grab storm
    # went on for minutes after its client had gone.
    room, storm, pair, holds, connection, flood = await _held_storm(2000)
    await asyncio.get_running_loop().sock_sendall(pair.theirs, flood)
    receiving = asyncio.create_task(connection._receive_loop(room, storm))
    await _until(lambda: holds.count)
    pair.protocol.transport.abort()  # the socket lost while the connection is held
    holds.let_go.set()
    assert await asyncio.wait_for(receiving, 10) == "dropped"
    assert holds.count == 1 and room.stats.errors["rate_limited"] == 1
    pair.close()


async def test_requests_are_taken_in_the_reads_callback_and_a_hold_still_waits_its_tokens():
    # Taken at once while the loop waits (web.frame_reader's delivery), a request refused for
    # rate still holds the next ones (the reader queues them) until its tokens are back.
    room, storm, pair, holds, connection, flood = await _held_storm(8)
    receiving = asyncio.create_task(connection._receive_loop(room, storm))
    await _until(lambda: pair.protocol._deliver is not None)
    loop = asyncio.get_running_loop()
    await loop.sock_sendall(pair.theirs, _masked_text('{"type":"ping","seq":1,"time_s":0.0}'))
    await _until(lambda: room.inbox)  # a ping queued for the room's boundary
    assert pair.protocol.queue.empty() and holds.count == 0
    await loop.sock_sendall(pair.theirs, flood[len(_masked_text('{"type":"ping","seq":1,'
                                                                 '"time_s":0.0}')):])  # fmt: skip
    await _until(lambda: holds.count)  # the burst of 5 passed, the 6th refused, then held
    assert room.stats.errors["rate_limited"] == 1 and _refusals(storm) == 1
    assert len(room.inbox) == 5  # the last two wait for the hold
    holds.let_go.set()
    await _until(lambda: len(room.inbox) == 6)  # a token back: one passes, the last refused
    assert room.stats.errors["rate_limited"] == 2
    pair.protocol.transport.abort()
    assert await asyncio.wait_for(receiving, 10) == "dropped"
    assert pair.protocol._deliver is None  # the loop's end clears it
    pair.close()
