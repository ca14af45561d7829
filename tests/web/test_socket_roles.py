"""Roles on the server: observers never change the tissue; instructor commands at one tick."""

import asyncio

import numpy as np
from wsclient import User, top_node


async def test_observer_is_refused_and_sees_nothing_change(server):
    room = await server.create_room()
    observer = await User(server, room, role="observer", name="o").connect()
    for kind, fields in (("grab", {"node": top_node()}), ("drag", {"target_m": [0, 0, 0]}),
                         ("push", {"force_n": [0, 0, 0]}), ("release", {}), ("reset", {}),
                         ("freeze", {})):  # fmt: skip
        seq = await observer.request(kind, **fields)
        assert (await observer.wait_message("error", seq=seq)).code == "forbidden"
    assert not server.registry.get(room["room"]).sim.contacts
    stats = await observer.wait_message("stats")
    assert stats.physics_hz > 0
    await observer.close()


async def test_trainee_may_not_run_instructor_commands(server):
    room = await server.create_room()
    trainee = await User(server, room, name="t").connect()
    for kind in ("freeze", "reset", "release_user", "remove_user"):
        fields = {"user": 1} if kind.endswith("_user") else {}
        seq = await trainee.request(kind, **fields)
        assert (await trainee.wait_message("error", seq=seq)).code == "forbidden"
    await trainee.close()


async def test_instructor_commands_take_effect_at_one_tick_every_client_is_told(server):
    room = await server.create_room()
    instructor = await User(server, room, role="instructor", name="i").connect()
    trainees = [await User(server, room, name=f"t{k}").connect() for k in range(2)]
    node = top_node()
    await trainees[0].request("grab", node=node)
    await trainees[0].wait_message("grab_granted")
    await trainees[0].request("drag", target_m=(trainees[0].rest[node] + [0, 0.005, 0]).tolist())
    await trainees[0].wait_frames(3)

    seq = await instructor.request("freeze")
    changes = [await u.wait_message("room_changed", seq=seq) for u in (instructor, *trainees)]
    assert len({c.tick for c in changes}) == 1 and changes[0].settings.frozen
    tick = changes[0].tick
    await trainees[1].wait_frames(3)
    assert {f.tick for f in trainees[1].frames[-2:]} == {tick}  # the clock stopped at that tick
    seq = await instructor.request("resume")
    await trainees[1].wait_message("room_changed", seq=seq, change="resume")

    material = {"stiffness_n_per_m": [10, 1, 10], "retardation_time_s": 0,
                "relaxation_ratio": 0, "relaxation_time_s": 0.1, "stiffening": 0}  # fmt: skip
    seq = await instructor.request("set_material", material=material)
    changed = await trainees[1].wait_message("room_changed", seq=seq)
    assert changed.change == "material" and changed.settings.material.stiffness_n_per_m[1] == 1
    seq = await instructor.request("set_depth", policy="adaptive", depth=4)
    changed = await trainees[1].wait_message("room_changed", seq=seq)
    assert changed.settings.depth_policy == "adaptive" and changed.settings.depth == 4

    seq = await instructor.request("reset")
    for user in (instructor, *trainees):
        change = await user.wait_message("room_changed", seq=seq)
        ended = await user.wait_message("grab_ended", reason="reset")
        assert ended.tick == change.tick
        # The frame after room_changed is the reset's snapshot, at that tick.
        await user.wait(lambda u=user, t=change.tick: any(
            f.kind == "snapshot" and f.tick == t for f in u.frames))  # fmt: skip
        snap = next(f for f in user.frames if f.kind == "snapshot" and f.tick == change.tick)
        assert np.allclose(snap.node_position, 0, atol=1e-6)
        assert np.allclose(user.position, user.rest, atol=1e-5)
    for user in (instructor, *trainees):
        await user.close()


async def test_instructor_releases_and_removes_a_user(server):
    room = await server.create_room()
    instructor = await User(server, room, role="instructor", name="i").connect()
    trainee = await User(server, room, name="t").connect()
    other = await User(server, room, name="o").connect()
    await trainee.request("grab", node=top_node())
    await trainee.wait_message("grab_granted")
    seq = await instructor.request("release_user", user=trainee.welcome.client_id)
    ended = await other.wait_message("grab_ended", user=trainee.welcome.client_id)
    assert ended.reason == "overridden"
    seq = await instructor.request("release_user", user=trainee.welcome.client_id)
    assert (await instructor.wait_message("error", seq=seq)).code == "no_grab"
    seq = await instructor.request("remove_user", user=999)
    assert (await instructor.wait_message("error", seq=seq)).code == "no_such_user"
    await instructor.request("remove_user", user=trainee.welcome.client_id, reason="break time")
    assert await trainee.wait_closed() == 4004
    assert trainee.close_reason == "break time"
    left = await other.wait_roster("left", user=trainee.welcome.client_id)
    assert left.reason == "removed"
    await instructor.close()
    await other.close()


async def test_observers_in_step_share_one_delta_based_on_their_previous_frame(server):
    # rooms.delta: watchers holding the same share get one encoding, renumbered per client.
    # They never ack, so a per-client delta would stay based on their snapshot.
    room = await server.create_room()
    trainee = await User(server, room, name="t").connect()
    observers = [
        await User(server, room, role="observer", name=f"o{k}", ack=False).connect()
        for k in range(3)
    ]
    node = top_node()
    await trainee.request("grab", node=node)
    await trainee.wait_message("grab_granted")
    await trainee.request("drag", target_m=(trainee.rest[node] + [0, 0.005, 0]).tolist())
    for observer in observers:
        await observer.wait(lambda o=observer: sum(len(f.node_index) > 0 for f in o.frames) >= 4)
    by_tick = [{f.tick: f for f in o.frames if f.kind == "delta"} for o in observers]
    common = sorted(set.intersection(*(set(t) for t in by_tick)))
    moving = [t for t in common if len(by_tick[0][t].node_index)]
    assert moving
    for tick in moving:
        first = by_tick[0][tick]
        for frames in by_tick[1:]:
            assert np.array_equal(frames[tick].node_index, first.node_index)
            assert np.array_equal(frames[tick].node_position, first.node_position)
    for observer in observers:
        deltas = [f for f in observer.frames if f.kind == "delta"]
        assert all(f.base_seq == f.frame_seq - 1 for f in deltas)
    for user in (trainee, *observers):
        await user.close()


async def test_observers_get_what_they_can_see_and_the_room_exactly_once_it_rests(server):
    # rooms.watch: observers' frames leave out moves below observer_threshold_m while the
    # tissue moves, then carry what is left once it stops.
    room = await server.create_room()
    server_room = server.registry.get(room["room"])
    trainee = await User(server, room, name="t").connect()
    observer = await User(server, room, role="observer", name="o").connect()
    node = top_node()
    await trainee.request("grab", node=node)
    await trainee.wait_message("grab_granted")
    await trainee.request("drag", target_m=(trainee.rest[node] + [0, 0.005, 0]).tolist())
    await trainee.wait_frames(10)
    await trainee.request("release")

    async def rests():  # and every client holds it: the room then idles (rooms.room.Room.idle)
        while not server_room.idle:
            await asyncio.sleep(0.02)

    await asyncio.wait_for(rests(), timeout=30)
    last = server_room.broadcast.last_sent.tick
    for user in (trainee, observer):
        await user.wait(lambda u=user: u.frames[-1].tick == last)
    assert np.array_equal(observer.position, trainee.position)
    sent = [
        sum(len(f.node_index) for f in u.frames if f.kind == "delta") for u in (trainee, observer)
    ]
    assert sent[1] < sent[0] / 2  # 16,900 against 5,322 here; with exact observers, equal
    for user in (trainee, observer):
        await user.close()
