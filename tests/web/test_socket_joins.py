"""Joins into a room at its pace (web.join_gate) and requests refused by their frame's head
(web.frame_head), through a real socket."""

import dataclasses
import threading

from wsclient import Server, User

import wire
from web.frame_head import request_head


async def _join(server: Server, room: dict, name: str) -> User:
    """``name`` sends its join and does not wait for a welcome."""
    user = User(server, room, name=name)
    token = await server.token(room["room"], "trainee", name)
    await user.connect(join=False)
    await user.send_json({"type": "join", "seq": 1, "room": room["room"], "role": "trainee",
                          "credentials": token, "protocol": wire.PROTOCOL_VERSION,
                          "client": name})  # fmt: skip
    return user


async def test_a_join_whose_turn_comes_after_its_deadline_is_closed_4002(settings):
    paced = dataclasses.replace(settings, join_rate_per_s=0.01, join_burst=1)  # 100 s a turn
    async with Server(paced) as server:
        room, other = await server.create_room(), await server.create_room()
        first = await User(server, room, name="a").connect()
        assert first.welcome is not None
        second = await _join(server, room, "b")
        assert await second.wait_closed() == wire.CLOSE_CODES["join_timeout"]
        assert second.welcome is None
        assert (await User(server, other, name="c").connect()).welcome is not None  # its own


async def test_a_frame_over_its_rate_is_refused_by_its_head_whatever_follows(settings):
    limits = settings.room_config(rate_limit_per_s=0.01, rate_burst=1)  # one, then none
    async with Server(dataclasses.replace(settings, room=limits)) as server:
        room = await server.create_room()
        user = await User(server, room, ack=False).connect()
        await user.wait_message("pong", seq=await user.request("ping", time_s=0.0))  # the one
        broken = '{"type":"ping","seq":77,"time_s":'  # would be bad_json if it were decoded
        assert request_head(broken) == ("ping", 77)
        await user.ws.send(broken)
        refused = await user.wait_message("error", seq=77)
        assert refused.code == "rate_limited"


async def test_a_join_over_sqlite_is_admitted_on_the_event_loop_itself(settings):
    # web.access admits_in_line: the token's reads cost less than the hop to a thread and back.
    async with Server(settings) as server:
        threads: list[int] = []
        server.app.state.access.admitters.insert(
            0, lambda room, role, token: threads.append(threading.get_ident())
        )
        room = await server.create_room()
        assert (await User(server, room, name="a").connect()).welcome is not None
        assert threads == [threading.get_ident()]
