"""Bad input never hurts a room: each gets its error code, abuse its close code; the room keeps
stepping and the other users see nothing of it (issue 5). That bad requests change nothing of
the room's state is proven without a socket (tests/rooms/test_core.py)."""

import dataclasses
import json

import pytest
from wsclient import Server, User, top_node

BAD = [
    ("{not json", "bad_json"),
    ('{"type": "grab", "seq": 5, "node": NaN}', "bad_json"),
    ('{"type": "teleport", "seq": 5}', "unknown_type"),
    ('{"type": "grab", "seq": 5, "node": "seven"}', "bad_type"),
    ('{"type": "push", "seq": 5, "force_n": [1e999, 0, 0]}', "not_finite"),
    ('{"type": "push", "seq": 5, "force_n": [5000, 0, 0]}', "bad_value"),
    ('{"type": "drag", "seq": 5, "target_m": [0, 0]}', "bad_value"),
    ('{"type": "grab", "seq": 5, "node": 600}', "bad_value"),  # node id ≥ N (600 nodes)
    ('{"type": "grab", "seq": 5, "triangle": 99999, "barycentric": [1, 0, 0]}', "bad_value"),
    ('{"type": "grab", "seq": 5}', "bad_value"),
    ('{"type": "drag", "seq": 5, "target_m": [0, 0, 0], "extra": 1}', "unknown_field"),
    ('{"type": "join", "seq": 5, "room": "r", "role": "trainee", "credentials": "", '
     '"protocol": 1, "client": "x"}', "already_joined"),
    ('{"type": "release", "seq": 5}', "no_grab"),
    ('{"type": "welcome", "seq": 5}', "unknown_type"),
]  # fmt: skip


async def test_each_bad_input_gets_its_code_and_the_others_see_nothing(server):
    room = await server.create_room()
    bystander = await User(server, room, name="bystander").connect()
    node = top_node()
    await bystander.request("grab", node=node)
    await bystander.wait_message("grab_granted")
    attacker = await User(server, room, name="attacker").connect()
    seen = len(bystander.messages)
    served = server.registry.get(room["room"])
    await bystander.wait_frames(30)  # warmed up
    cycles = served.stats.cycles
    for text, code in BAD:
        before = len(attacker.errors())
        await attacker.ws.send(text)
        await attacker.wait(lambda b=before: len(attacker.errors()) > b)
        error = attacker.errors()[-1]
        assert error.code == code, (text, error)
        assert error.seq in (5, None)
    await attacker.wait_frames(15)  # still served
    others = [m for m in bystander.messages[seen:] if m.type not in ("force", "lock", "roster")]
    assert others == []
    assert served.stats.cycles > cycles and served.stats.engine_failures == 0
    await attacker.close()
    await bystander.close()


async def test_an_oversized_message_is_too_large_and_closed(server):
    room = await server.create_room()
    user = await User(server, room).connect()
    await user.ws.send(json.dumps({"type": "ping", "seq": 1, "time_s": 0, "pad": "x" * 20000}))
    assert await user.wait_closed() == 4009
    assert user.errors()[-1].code == "too_large"


async def test_a_binary_frame_closes_with_protocol_error(server):
    room = await server.create_room()
    user = await User(server, room).connect()
    await user.ws.send(b"SR\x01\x02garbage")
    assert await user.wait_closed() == 4000


async def test_repeated_bad_frames_close_with_protocol_error(server):
    room = await server.create_room()
    user = await User(server, room).connect()
    for _ in range(server.settings.room.bad_frame_strikes + 1):
        await user.ws.send("{")
    assert await user.wait_closed() == 4000


@pytest.fixture
async def limited(settings):
    room = settings.room_config(rate_limit_per_s=20, rate_burst=5, rate_strikes=30)
    settings = dataclasses.replace(settings, room=room)
    async with Server(settings) as running:
        yield running


async def test_requests_above_the_rate_limit_are_refused_then_closed(limited):
    room = await limited.create_room()
    user = await User(limited, room, ack=False).connect()
    for k in range(10):
        await user.request("ping", time_s=k)
    await user.wait(lambda: any(e.code == "rate_limited" for e in user.errors()))
    for k in range(60):
        await user.request("ping", time_s=k)
    assert await user.wait_closed() == 4000


def test_the_fast_ack_path_agrees_with_the_decoder():
    # web.socket takes canonical acks without the full decoder; where it does, the decoder
    # must give the same message, and everything else must be left to the decoder.
    import wire
    from web.socket import _CANONICAL_ACK, _MAX_SEQ

    texts = [
        '{"type":"ack","seq":0,"frame":1}', '{"type":"ack","seq":7,"frame":4294967295}',
        '{"type":"ack","seq":4294967295,"frame":9}', '{"type":"ack","seq":4294967296,"frame":9}',
        '{"type":"ack","seq":7,"frame":0}', '{"type":"ack","seq":07,"frame":1}',
        '{"type":"ack","seq":7,"frame":1.0}', '{"type":"ack", "seq":7,"frame":1}',
        '{"type":"ack","frame":1,"seq":7}', '{"type":"ack","seq":7,"frame":1,"x":1}',
        '{"type":"ack","seq":7,"frame":12345678901}',
    ]  # fmt: skip
    fast = 0
    for text in texts:
        match = _CANONICAL_ACK.fullmatch(text)
        if match and int(match[1]) <= _MAX_SEQ and 1 <= int(match[2]) <= _MAX_SEQ:
            fast += 1
            assert wire.decode_control(text, sender="client") == wire.Ack(
                seq=int(match[1]), frame=int(match[2])
            )
    assert fast == 3
