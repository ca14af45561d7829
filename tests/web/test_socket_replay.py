"""A recorded session watched as a replay over the socket (issue 19 item 2): the welcome and
where the replay is, playing to the end with every hash matching, seeking, and the requests it
refuses (seek past the end, speeds out of range, every live request)."""

import numpy as np
from replayed import instructor, open_replay, record_session, replay_event, watcher
from wsclient import SMALL, top_node

REPLACED = 4011


async def test_a_watcher_plays_the_session_to_its_end_every_hash_matching(server):
    _, session_id = await record_session(server)
    opened = (await open_replay(server, session_id)).json()
    user = await watcher(server, opened)
    first = await user.wait_message("replay")
    assert (first.tick, first.playing, first.speed) == (opened["start_tick"], False, 1.0)
    assert user.welcome.client_id >= 2**31 and user.welcome.role == "instructor"
    await user.request("replay_speed", speed=8.0)
    await user.request("replay_play")
    last = await replay_event(user, tick=opened["end_tick"], playing=False)
    assert last.mismatch_tick is None and last.checked_tick == opened["end_tick"]
    assert not last.truncated
    assert any(m.type == "grab_granted" and m.user == 1 for m in user.messages)
    assert any(m.type == "forces" for m in user.messages)
    await user.wait(lambda: user.frames[-1].tick == opened["end_tick"])
    ticks = [f.tick for f in user.frames]
    # Frames stream in order; how many depends on the machine's load (a late replay drops its
    # debt, docs/decisions/replay-room.md), so only a few are asked for.
    assert ticks == sorted(ticks) and len(set(ticks)) >= 4
    assert not user.errors()
    await user.close()


async def test_a_seek_brings_the_state_there_and_a_seek_back_the_rest_position(server):
    _, session_id = await record_session(server)
    opened = (await open_replay(server, session_id)).json()
    user = await watcher(server, opened)
    await user.wait_message("replay")
    room = server.registry.get(opened["room"])
    node, middle = top_node(), (opened["start_tick"] + opened["end_tick"]) // 2
    await user.request("replay_seek", tick=middle)
    await replay_event(user, tick=middle)
    await user.wait(lambda: user.frames[-1].tick == middle)
    held = room.core.sim.state.node_position[node]
    assert np.allclose(user.position[node], held, atol=1e-5)
    assert np.linalg.norm(held - user.rest[node]) > 1e-4  # the drag moved it
    await user.request("replay_seek", tick=opened["start_tick"])
    await replay_event(user, tick=opened["start_tick"])
    await user.wait(lambda: user.frames[-1].tick == opened["start_tick"])
    assert np.allclose(user.position[node], user.rest[node], atol=1e-5)
    await user.close()


async def test_the_sessions_force_breaches_replay_as_they_happened(server):
    live = []
    body = {**SMALL, "force_limits": {"warning_n": 0.002, "damage_n": 0.004}}
    _, session_id = await record_session(server, body=body, seen=live)
    breached = [(m.user, m.tick, m.level) for m in live if m.type == "force_breach"]
    assert {level for _, _, level in breached} == {"warning", "damage"}
    opened = (await open_replay(server, session_id)).json()
    user = await watcher(server, opened)
    await user.request("replay_speed", speed=8.0)
    await user.request("replay_play")
    await replay_event(user, tick=opened["end_tick"], playing=False)
    replayed = [(m.user, m.tick, m.level) for m in user.messages if m.type == "force_breach"]
    assert replayed == breached
    await user.close()


async def test_seeks_past_the_end_and_speeds_out_of_range_are_bad_value(server):
    _, session_id = await record_session(server, frames=9)
    opened = (await open_replay(server, session_id)).json()
    user = await watcher(server, opened)
    await user.wait_message("replay")
    seq = await user.request("replay_seek", tick=opened["end_tick"] + 1)
    error = await user.wait_message("error", seq=seq)
    assert error.code == "bad_value" and "outside the recording" in error.message
    for speed in (-1.0, 0.0, 0.2, 8.5):
        seq = await user.request("replay_speed", speed=speed)
        assert (await user.wait_message("error", seq=seq)).code == "bad_value"
    seq = await user.request("replay_seek", tick=-5)
    assert (await user.wait_message("error", seq=seq)).code == "bad_value"
    await user.close()


async def test_every_live_request_is_read_only(server):
    _, session_id = await record_session(server, frames=9)
    opened = (await open_replay(server, session_id)).json()
    user = await watcher(server, opened)
    await user.wait_message("replay")
    for kind, fields in (("grab", {"node": top_node()}), ("drag", {"target_m": [0, 0, 0]}),
                         ("release", {}), ("freeze", {}), ("reset", {}),
                         ("remove_user", {"user": 1})):  # fmt: skip
        seq = await user.request(kind, **fields)
        assert (await user.wait_message("error", seq=seq)).code == "read_only"
    room = server.registry.get(opened["room"])
    assert room.tick == opened["start_tick"] and not room.core.sim.contacts
    await user.close()


async def test_two_watchers_share_one_playback_and_one_person_joins_once(server):
    _, as_alice = await instructor(server, "Alice")
    async with as_alice:
        _, session_id = await record_session(server, as_alice, frames=9)
        first = (await open_replay(server, session_id, as_alice)).json()
        again = (await open_replay(server, session_id)).json()  # the operator
    assert again["room"] == first["room"] and again["reused"] and not first["reused"]
    alice, operator = await watcher(server, first, "alice"), await watcher(server, again, "op")
    await operator.wait_message("replay")
    await alice.request("replay_seek", tick=first["end_tick"])
    assert (await replay_event(operator, tick=first["end_tick"])).playing is False
    assert alice.welcome.client_id != operator.welcome.client_id
    again_alice = await watcher(server, first, "alice")  # her pass again: her identity back
    assert again_alice.welcome.client_id == alice.welcome.client_id
    assert await alice.wait_closed() == REPLACED
    await again_alice.close()
    await operator.close()
