"""Join, welcome, snapshot, late joiner, resume (SPEC §1.5, §1.6, §2)."""

import asyncio
import dataclasses

import numpy as np
from wsclient import Server, User, top_node

import wire

CODES = {"unauthorised": 4003, "unsupported_version": 4001, "join_timeout": 4002, "replaced": 4011}


async def test_join_gets_welcome_then_snapshot_then_deltas(server):
    room = await server.create_room()
    user = await User(server, room).connect()
    assert user.welcome.room == room["room"] and user.welcome.role == "trainee"
    assert user.welcome.settings.physics_hz == 1000 and user.welcome.settings.send_hz == 30
    assert len(user.rest) == 600
    await user.wait_frames(1)
    await user.request("grab", node=top_node())  # a room at rest sends nothing (SPEC §1.6)
    await user.request("drag", target_m=(user.rest[top_node()] + [0, 0.002, 0]).tolist())
    await user.wait_frames(3)
    assert user.frames[0].kind == "snapshot"
    assert all(f.kind == "delta" for f in user.frames[1:])
    await user.close()


async def test_wrong_credentials_are_refused_and_closed(server):
    room = await server.create_room()
    user = await User(server, room).connect(credentials="not-the-token")
    assert await user.wait_closed() == CODES["unauthorised"]
    assert user.errors()[0].code == "unauthorised"
    # Another role's token is wrong too.
    trainee = await server.token(room["room"], "trainee", "u")
    user = await User(server, room, role="instructor").connect(credentials=trainee)
    assert await user.wait_closed() == CODES["unauthorised"]
    assert "for the trainee role" in user.errors()[0].message


async def test_unsupported_version_lists_the_supported_ones(server):
    room = await server.create_room()
    user = await User(server, room).connect(protocol=1)  # the version before resume tokens
    assert await user.wait_closed() == CODES["unsupported_version"]
    error = user.errors()[0]
    assert error.code == "unsupported_version" and error.supported_versions == tuple(
        wire.SUPPORTED_VERSIONS
    )


async def test_requests_before_join_are_not_joined_and_silence_times_out(server):
    room = await server.create_room()
    user = await User(server, room).connect(join=False)
    await user.request("grab", node=1)
    error = await user.wait_message("error")
    assert error.code == "not_joined"
    await user.request("ping", time_s=1.5)
    pong = await user.wait_message("pong")
    assert pong.time_s == 1.5
    assert await user.wait_closed() == CODES["join_timeout"]


async def test_late_joiner_reconstructs_the_servers_state_exactly(server):
    room = await server.create_room()
    first = await User(server, room, name="first").connect()
    node = top_node()
    await first.request("grab", node=node)
    await first.wait_message("grab_granted")
    target = (first.rest[node] + np.array([0.0, 0.01, 0.0])).tolist()
    await first.request("drag", target_m=target)
    await first.wait_frames(5)
    late = await User(server, room, name="late").connect()
    await late.wait_frames(3)
    held = await late.wait_message("grab_granted")  # the grab in force, told to the late joiner
    assert held.node == node and held.user == first.welcome.client_id
    await first.request("release")
    await _check_consistent(server, room, [first, late])
    await first.close()
    await late.close()


async def _check_consistent(server, room_json, users):
    """Between two sends, every client holds the server's latest sent state within the bound."""
    room = server.registry.get(room_json["room"])
    while True:
        sent = room.broadcast.last_sent
        for user in users:
            await user.wait(lambda u=user, s=sent: u.frames and u.frames[-1].tick >= s.tick)
        if all(u.frames[-1].tick == sent.tick for u in users) and room.broadcast.last_sent is sent:
            break  # every client holds the same send
    # Per axis: the threshold (a watcher's: its role's view's, rooms.watch), plus half a
    # quantum and float32 rounding (SPEC §8.4).
    for user in users:
        view = room.broadcast.views.get(user.role)
        threshold = room.broadcast.threshold if view is None else view.threshold_m
        bound = threshold + room.broadcast.quantiser.half_step_m + 1e-7
        error = np.abs(user.position - sent.position).max()
        assert error <= bound, (user.name, error, bound)


async def test_resume_keeps_the_identity_within_the_grace_period(server):
    room = await server.create_room()
    other = await User(server, room, name="other").connect()
    user = await User(server, room, name="alice").connect()
    user_id, token = user.welcome.client_id, user.welcome.resume_token
    assert token != other.welcome.resume_token
    user.ws.transport.abort()  # dropped, not closed
    await user.wait_closed()
    server_room = server.registry.get(room["room"])
    await other.wait(lambda: server_room.users[user_id].client is None)  # the server noticed
    again = await User(server, room, name="alice").connect(resume_token=token)
    assert again.welcome.client_id == user_id
    assert again.welcome.resume_token == token
    assert not other.roster("left")
    await again.close()
    left = await other.wait_roster("left", user=user_id)
    assert left.reason == "left"
    await other.close()


async def test_another_person_of_the_same_name_does_not_take_a_dropped_identity(server):
    room = await server.create_room()
    other = await User(server, room, name="other").connect()
    user = await User(server, room, name="alice").connect()
    user_id = user.welcome.client_id
    user.ws.transport.abort()
    await user.wait_closed()
    server_room = server.registry.get(room["room"])
    await other.wait(lambda: server_room.users[user_id].client is None)
    # Invited under the same name, they are other people (other invitations).
    tokens = [(await server.invite(room["room"], name="alice"))["token"] for _ in range(2)]
    impostor = await User(server, room, name="alice", token=tokens[0]).connect()
    guess = await User(server, room, name="alice", token=tokens[1]).connect(resume_token="A" * 32)
    assert impostor.welcome.client_id != user_id and guess.welcome.client_id != user_id
    assert server_room.users[user_id].client is None  # still waiting for its owner
    for client in (impostor, guess, other):
        await client.close()


async def test_a_token_of_another_role_does_not_resume(server):
    room = await server.create_room()
    trainee = await User(server, room, name="ann").connect()
    token = trainee.welcome.resume_token
    observer = await User(server, room, name="ann", role="observer").connect(resume_token=token)
    assert observer.welcome.client_id != trainee.welcome.client_id
    await trainee.request("ping", time_s=1.0)
    await trainee.wait_message("pong")  # the trainee's connection is untouched
    await observer.close()
    await trainee.close()


async def test_resuming_a_live_identity_replaces_its_connection(server):
    """A reconnect that arrives before the server saw the old socket die takes the identity,
    and its grab: the old connection is closed with 4011 (so it does not reconnect)."""
    room = await server.create_room()
    other = await User(server, room, name="other").connect()
    user = await User(server, room, name="alice").connect()
    await user.request("grab", node=top_node())
    await user.wait_message("grab_granted")
    again = await User(server, room, name="alice").connect(resume_token=user.welcome.resume_token)
    assert await user.wait_closed() == CODES["replaced"]
    assert again.welcome.client_id == user.welcome.client_id
    granted = await again.wait_message("grab_granted", user=again.welcome.client_id)
    assert granted.node == top_node()
    await again.request("drag", target_m=(again.rest[top_node()] + [0.0, 0.005, 0.0]).tolist())
    await again.wait_message("force")  # the grab lives on under the new connection
    assert not other.roster("left")
    await again.close()
    await other.close()


async def test_consistency_at_random_moments(server):
    room = await server.create_room()
    rng = np.random.default_rng(5)
    users = [await User(server, room, name=f"u{i}").connect() for i in range(2)]
    watchers = [
        await User(server, room, role=r, name=r).connect() for r in ("observer", "instructor")
    ]
    nodes = [top_node(ix=2, iz=2), top_node(ix=7, iz=7)]
    for user, node in zip(users, nodes, strict=True):
        await user.request("grab", node=node)
        await user.wait_message("grab_granted")
    server_room = server.registry.get(room["room"])
    for _ in range(4):
        for user, node in zip(users, nodes, strict=True):
            offset = rng.uniform(-0.004, 0.004, 3)
            await user.request("drag", target_m=(user.rest[node] + offset).tolist())
        await users[0].wait_frames(int(rng.integers(1, 5)))
        await _check_consistent(server, room, users + watchers)
    assert server_room.stats.active_nodes > 0
    for user in users + watchers:
        await user.close()


async def test_a_client_silent_for_the_idle_timeout_is_closed_and_one_that_talks_is_not(settings):
    async with Server(dataclasses.replace(settings, idle_timeout_s=1.0)) as server:
        room = await server.create_room()
        quiet = await User(server, room, name="quiet", ack=False).connect()
        talking = await User(server, room, name="talking").connect()
        closed = asyncio.create_task(quiet.wait_closed(timeout=20))
        while not closed.done():
            await talking.request("ping", time_s=0.0)
            await asyncio.sleep(0.2)
        for _ in range(8):  # past its own timer, which finds a frame since and is re-armed
            await talking.request("ping", time_s=0.0)
            await asyncio.sleep(0.2)
        assert closed.result() == 4008 and "nothing for 1 s" in quiet.close_reason
        assert talking.close_code is None
        await talking.close()


async def test_a_connection_that_keeps_sending_before_its_join_is_closed_4000(server):
    # SPEC §1.5: each would cost a decode and an answer until the join deadline.
    room = await server.create_room()
    user = await User(server, room).connect(join=False)
    allowed = server.settings.max_messages_before_join
    for k in range(allowed):
        await user.request("ping", time_s=float(k))
    await user.wait(lambda: len([m for m in user.messages if m.type == "pong"]) == allowed)
    await user.request("grab", node=1)
    assert await user.wait_closed() == wire.CLOSE_CODES["protocol_error"]
    assert user.errors() == []  # the one past the limit is not answered


async def test_a_join_after_pings_up_to_the_limit_is_welcomed(server):
    room = await server.create_room()
    user = await User(server, room).connect(join=False)
    for k in range(server.settings.max_messages_before_join):
        await user.request("ping", time_s=float(k))
    await user.send_json({"type": "join", "seq": 100, "room": room["room"], "role": "trainee",
                          "credentials": await server.token(room["room"], "trainee", "late"),
                          "protocol": wire.PROTOCOL_VERSION, "client": "late"})  # fmt: skip
    await user.wait(lambda: user.position is not None)
    await user.close()
