"""A slow client never slows the room or the others: its deltas coalesce, then it is told why
and closed (4007); everyone else keeps the send rate (issue 5)."""

import asyncio
import dataclasses
import json
import socket
import time

import pytest
import websockets
from wsclient import Server, User, top_node

import wire


@pytest.fixture
async def server(settings):
    room = settings.room_config(too_slow_s=1.0, resume_grace_s=0.2)
    settings = dataclasses.replace(settings, idle_timeout_s=30.0, room=room)
    async with Server(settings) as running:
        yield running


async def _stalled_client(server, room) -> websockets.ClientConnection:
    """A client that joins, then never reads: a tiny receive buffer and a one-message queue."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)
    sock.setblocking(False)
    port = int(server.ws_url.split(":")[2].split("/")[0])
    await asyncio.get_running_loop().sock_connect(sock, ("127.0.0.1", port))
    ws = await websockets.connect(server.ws_url, sock=sock, max_queue=1, max_size=None,
                                  ping_interval=None)  # fmt: skip
    await ws.send(json.dumps({"type": "join", "seq": 1, "room": room["room"], "role": "trainee",
                              "credentials": await server.token(room["room"], "trainee",
                                                                "stalled"),
                              "protocol": wire.PROTOCOL_VERSION, "client": "stalled"}))  # fmt: skip
    return ws, sock


async def _frame_rate(user: User, seconds: float) -> float:
    start, t0 = len(user.frames), time.monotonic()
    await user.wait(lambda: time.monotonic() - t0 >= seconds, timeout=seconds + 5)
    return (len(user.frames) - start) / (time.monotonic() - t0)


async def test_a_stalled_client_does_not_change_the_others_frame_rate(server):
    room = await server.create_room({"lattice": {"shape": [20, 10, 20]}, "depth": 8})
    served = server.registry.get(room["room"])
    mover = await User(server, room, name="mover").connect()
    node = top_node((20, 10, 20), 10, 10)
    await mover.request("grab", node=node)
    await mover.wait_message("grab_granted")
    await mover.wait_frames(30)  # warmed up
    before = await _frame_rate(mover, 1.5)
    stalled, sock = await _stalled_client(server, room)
    stalled_id = (await mover.wait_roster("joined", name="stalled")).user

    async def wiggle():
        k = 0
        while True:
            k += 1
            dy = 0.006 if k % 2 else -0.002
            await mover.request("drag", target_m=(mover.rest[node] + [0, dy, 0]).tolist())
            await mover.wait_frames(2)

    wiggling = asyncio.create_task(wiggle())
    try:
        during = await _frame_rate(mover, 2.0)
        left = await mover.wait_roster("left", user=stalled_id, timeout=40)
        assert left.reason in ("disconnected", "timeout")
        assert served.stats.closes[4007] == 1
    finally:
        wiggling.cancel()
    # A ratio in one run, not an absolute rate: on a loaded 2-core machine the send rate itself
    # can sag for everyone, which is not what this test is about.
    assert during > 0.8 * before and before > 0.3 * 30, (before, during)
    assert served.stats.errors.get("internal", 0) == 0
    await mover.close()
    stalled.transport.abort()
    sock.close()
