"""Grabs: merged regions, leases, release on disconnect, reaction forces (issue 5)."""

import numpy as np
from wsclient import User, top_node


async def _grab(user: User, node: int):
    seq = await user.request("grab", node=node)
    return await user.wait_message("grab_granted", seq=seq, user=user.welcome.client_id)


async def test_two_users_regions_are_simulated_together_and_merge_when_they_overlap(server):
    room = await server.create_room({"lattice": {"shape": [10, 6, 10]}, "depth": 2})
    a = await User(server, room, name="a").connect()
    b = await User(server, room, name="b").connect()
    sim_room = server.registry.get(room["room"])
    far = (top_node(ix=1, iz=1), top_node(ix=8, iz=8))
    for user, node in zip((a, b), far, strict=True):
        await _grab(user, node)
        await user.request("drag", target_m=(user.rest[node] + [0, 0.003, 0]).tolist())
    await a.wait(lambda: sim_room.stats.regions == 2)
    apart = sim_room.stats.active_nodes
    # Both regions move in one room state, seen by both users.
    await a.wait_frames(3)
    for user in (a, b):
        for node in far:
            assert user.position[node][1] > user.rest[node][1] + 1e-4
    # b moves next to a: the regions overlap and merge into one.
    await b.request("release")
    near = top_node(ix=2, iz=1)
    await _grab(b, near)
    await b.request("drag", target_m=(b.rest[near] + [0, 0.003, 0]).tolist())
    await a.wait(lambda: sim_room.stats.regions == 1 and len(sim_room.sim.contacts) == 2)
    assert sim_room.stats.active_nodes < apart
    await a.close()
    await b.close()


async def test_a_locked_node_is_refused_naming_the_holder_and_freed_on_disconnect(server):
    room = await server.create_room()
    a = await User(server, room, name="alice").connect()
    b = await User(server, room, name="bob").connect()
    node = top_node()
    await _grab(a, node)
    lock = await b.wait_message("lock", user=a.welcome.client_id, held=True)
    assert node in lock.nodes
    seq = await b.request("grab", node=node)
    refused = await a.wait_message("grab_refused", seq=seq)  # everyone sees it
    assert refused.code == "node_locked" and refused.user == b.welcome.client_id
    assert refused.holder == a.welcome.client_id  # who holds it (SPEC §7.6)
    error = await b.wait_message("error", seq=seq)
    assert "alice" in error.message
    await a.close()
    freed = await b.wait_message("lock", user=a.welcome.client_id, held=False)
    assert node in freed.nodes
    await _grab(b, node)
    await b.close()


async def test_lock_radius_leases_the_neighbourhood(server):
    room = await server.create_room({"lattice": {"shape": [10, 6, 10]}, "lock_radius_m": 0.0045})
    a = await User(server, room, name="a").connect()
    b = await User(server, room, name="b").connect()
    await _grab(a, top_node(ix=5, iz=5))
    seq = await b.request("grab", node=top_node(ix=6, iz=5))  # one spacing away
    assert (await b.wait_message("grab_refused", seq=seq)).code == "node_locked"
    await _grab(b, top_node(ix=8, iz=5))
    await a.close()
    await b.close()


async def test_grabbing_user_gets_its_reaction_force_and_release_ends_it(server):
    room = await server.create_room()
    a = await User(server, room, name="a").connect()
    watcher = await User(server, room, role="observer", name="w").connect()
    node = top_node()
    await _grab(a, node)
    await a.request("drag", target_m=(a.rest[node] + [0, 0.004, 0]).tolist())

    def pulling(user):
        forces = [m for m in user.messages if m.type == "force"]
        return forces and forces[-1].force_n[1] < -1e-3  # the tissue pulls the tool back down

    def watched_pulling():
        forces = [m for m in watcher.messages if m.type == "forces"]
        return forces and forces[-1].forces[0].force_n[1] < -1e-3

    await a.wait(lambda: pulling(a))
    await watcher.wait(watched_pulling)
    await a.request("release")
    ended = await watcher.wait_message("grab_ended", user=a.welcome.client_id)
    assert ended.reason == "released"
    assert not [m for m in watcher.messages if m.type == "force"]  # watchers get `forces` only
    await a.close()
    await watcher.close()


async def test_watchers_get_every_hand_in_one_message_and_trainees_their_own(server):
    # SPEC §7.9 (protocol 3): one `forces` per send for observers and instructors.
    room = await server.create_room()
    a = await User(server, room, name="a").connect()
    b = await User(server, room, name="b").connect()
    observer = await User(server, room, role="observer", name="o").connect()
    instructor = await User(server, room, role="instructor", name="i").connect()
    hands = {}
    for user, ix in ((a, 2), (b, 7)):
        node = top_node(ix=ix)
        await _grab(user, node)
        await user.request("drag", target_m=(user.rest[node] + [0, 0.004, 0]).tolist())
        hands[user.welcome.client_id] = user

    def both_in_one(watcher):
        return any({f.user for f in m.forces} == set(hands)
                   for m in watcher.messages if m.type == "forces")  # fmt: skip

    for watcher in (observer, instructor):
        await watcher.wait(lambda w=watcher: both_in_one(w))
        assert not [m for m in watcher.messages if m.type == "force"]
    for me, user in hands.items():
        await user.wait(lambda u=user: any(m.type == "force" for m in u.messages))
        assert {m.user for m in user.messages if m.type == "force"} == {me}
        assert not [m for m in user.messages if m.type == "forces"]
    for user in (a, b, observer, instructor):
        await user.close()


async def test_push_and_surface_grab(server):
    room = await server.create_room()
    a = await User(server, room, name="a").connect()
    served = server.registry.get(room["room"])
    fixed = served.source.model.node_fixed
    triangle = next(t for t, c in enumerate(served.core.triangles) if not fixed[c].any())
    seq = await a.request("grab", triangle=triangle, barycentric=[0.1, 0.8, 0.1])
    granted = await a.wait_message("grab_granted", seq=seq)
    assert granted.node == int(served.core.triangles[triangle][1])  # the nearest corner
    node = top_node()
    await _grab(a, node)  # a second grab replaces the first
    await a.request("push", force_n=[0.0, -0.05, 0.0])
    await a.wait(lambda: a.position[node][1] < a.rest[node][1] - 1e-5)
    seq = await a.request("release")
    await a.wait_message("grab_ended")
    seq = await a.request("release")
    assert (await a.wait_message("error", seq=seq)).code == "no_grab"
    assert np.isfinite(a.position).all()
    await a.close()
