"""POST /api/sessions/{session}/replay: who may open a replay and join it, its faults (a room
deleted since, a keyframe that does not restore, hashes of another engine, a session cut off)
and its limits (the server's rooms and nodes, not the owner's open rooms; closed when no one
watches)."""

import asyncio
import dataclasses
import json

import pytest
from replayed import (
    instructor,
    open_replay,
    record_session,
    replay_event,
    watcher,
)
from sqlalchemy import update
from wsclient import SMALL, Server, User

from rooms.replay_room import ReplayRoom
from store.schema import session_hashes, session_keyframes, sessions

UNAUTHORISED = 4003


async def test_the_owner_and_the_operator_open_it_others_may_not(server):
    _, as_alice = await instructor(server, "Alice")
    _, as_bob = await instructor(server, "Bob")
    async with as_alice, as_bob:
        _, session_id = await record_session(server, as_alice, frames=9)
        assert (await server.http.post(f"/api/sessions/{session_id}/replay")).status_code == 401
        refused = await open_replay(server, session_id, as_bob)
        assert refused.status_code == 403 and refused.json()["detail"]["code"] == "forbidden"
        missing = await open_replay(server, "s-nothing-here", as_alice)
        assert missing.status_code == 404
        mine = await open_replay(server, session_id, as_alice)
        assert mine.status_code == 200, mine.text
        body = mine.json()
        assert body["room"] == f"replay-{session_id}" and body["role"] == "instructor"
        assert body["complete"] and not body["truncated"] and body["warning"] is None
        assert body["end_tick"] > body["start_tick"] and body["physics_hz"] == 1000.0
        operator = (await open_replay(server, session_id)).json()
        assert operator["room"] == body["room"] and operator["reused"]
        assert operator["credentials"] != body["credentials"]
        described = (await as_alice.get(f"/api/rooms/{body['room']}")).json()
        assert described["replay"]["session"] == session_id
        assert (await as_bob.get(f"/api/rooms/{body['room']}")).status_code == 403


async def test_a_pass_joins_its_replay_as_instructor_only_and_the_owners_token_does_too(server):
    alice, as_alice = await instructor(server, "Alice")
    async with as_alice:
        room, session_id = await record_session(server, as_alice, frames=9)
        opened = (await open_replay(server, session_id, as_alice)).json()
        replay_room = {"room": opened["room"]}
        observer = await User(server, replay_room, role="observer").connect(
            credentials=opened["credentials"]
        )
        assert await observer.wait_closed() == UNAUTHORISED
        stranger = await User(server, replay_room, role="instructor").connect(credentials="x" * 32)
        assert await stranger.wait_closed() == UNAUTHORISED
        trainee_token = await server.token(room["room"], "trainee", "ana")
        trainee = await User(server, replay_room, role="instructor").connect(
            credentials=trainee_token
        )
        assert await trainee.wait_closed() == UNAUTHORISED
        own = await User(server, replay_room, role="instructor", name="alice",
                         token=alice["token"]).connect()  # fmt: skip
        assert own.welcome.room == opened["room"]
        await own.close()


async def test_a_pass_of_an_instructor_revoked_since_joins_no_more(server):
    alice, as_alice = await instructor(server, "Alice")
    async with as_alice:
        _, session_id = await record_session(server, as_alice, frames=9)
        opened = (await open_replay(server, session_id, as_alice)).json()
        revoked = await server.admin.delete(f"/api/instructors/{alice['id']}")
        assert revoked.status_code == 204, revoked.text
        user = await User(server, {"room": opened["room"]}, role="instructor").connect(
            credentials=opened["credentials"]
        )
        assert await user.wait_closed() == UNAUTHORISED


async def test_a_replay_of_a_room_deleted_since_still_plays(server):
    room, session_id = await record_session(server, frames=9)
    assert (await server.admin.delete(f"/api/rooms/{room['room']}")).status_code == 204
    opened = await open_replay(server, session_id)
    assert opened.status_code == 200, opened.text
    user = await watcher(server, opened.json())
    await user.request("replay_seek", tick=opened.json()["end_tick"])
    assert (await replay_event(user, tick=opened.json()["end_tick"])).mismatch_tick is None
    await user.close()


async def test_a_session_whose_body_cannot_be_rebuilt_is_refused_saying_why(server):
    _, session_id = await record_session(server, frames=9)
    gone = {"kind": "upload", "body": "0" * 64, "filename": "liver.obj", "units": "mm",
            "build": "auto", "fixed": "bottom"}  # fmt: skip
    await asyncio.to_thread(
        _tamper, server,
        update(sessions).where(sessions.c.id == session_id).values(source=json.dumps(gone)),
    )  # fmt: skip
    refused = await open_replay(server, session_id)
    assert refused.status_code == 409, refused.text
    assert refused.json()["detail"]["code"] == "unavailable"
    assert "the session's body" in refused.json()["detail"]["message"]


def _tamper(server, statement) -> None:
    with server.app.state.store.database.engine.begin() as connection:
        connection.execute(statement)


async def test_a_first_keyframe_that_does_not_restore_is_refused_saying_why(server):
    _, session_id = await record_session(server, frames=9)
    where = session_keyframes.c.session_id == session_id
    await asyncio.to_thread(_tamper, server, update(session_keyframes).where(where).values(
        blob=b"not a checkpoint"))  # fmt: skip
    refused = await open_replay(server, session_id)
    assert refused.status_code == 409
    detail = refused.json()["detail"]
    assert detail["code"] == "not_replayable"
    assert session_id in detail["message"] and "engine" in detail["message"]
    assert server.registry.get(f"replay-{session_id}") is None


async def test_hashes_of_another_engine_are_reported_not_hidden(server):
    _, session_id = await record_session(server)
    table = sessions.c
    await asyncio.to_thread(_tamper, server, update(sessions).where(table.id == session_id).values(
        engine="softroom 0.0.1; checkpoint format 1; protocol 3"))  # fmt: skip
    hashes = session_hashes.c
    later = (hashes.session_id == session_id) & (hashes.tick > 0)
    await asyncio.to_thread(
        _tamper, server, update(session_hashes).where(later).values(state_hash="0" * 32)
    )
    opened = (await open_replay(server, session_id)).json()
    assert "softroom 0.0.1" in opened["warning"]
    user = await watcher(server, opened)
    await user.request("replay_speed", speed=8.0)
    await user.request("replay_play")
    last = await replay_event(user, tick=opened["end_tick"], playing=False)
    assert last.mismatch_tick is not None and last.mismatch_tick > 0
    await user.close()


async def test_a_session_still_recording_replays_to_its_last_chunk_not_truncated(server):
    room, session_id = await record_session(server, close=False)
    opened = (await open_replay(server, session_id)).json()
    assert opened["live"] and not opened["truncated"] and not opened["complete"]
    assert opened["end_tick"] <= server.registry.get(room["room"]).tick
    user = await watcher(server, opened)
    assert (await user.wait_message("replay")).truncated is False
    await user.close()


async def test_a_session_cut_off_says_truncated(server):
    _, session_id = await record_session(server)
    values = {"complete": False, "ended_at": None}  # as a server killed mid-session leaves it
    await asyncio.to_thread(
        _tamper, server, update(sessions).where(sessions.c.id == session_id).values(**values)
    )
    opened = (await open_replay(server, session_id)).json()
    assert opened["truncated"] and not opened["live"] and not opened["complete"]
    user = await watcher(server, opened)
    assert (await user.wait_message("replay")).truncated is True
    await user.close()


@pytest.fixture
async def tight(settings):
    """A server whose replays linger 0.3 s and whose instructors may hold one room open."""
    changed = dataclasses.replace(settings, replay_linger_s=0.3, max_open_rooms_per_instructor=1)
    async with Server(changed) as running:
        yield running


async def test_a_replay_counts_against_no_instructors_limit_and_closes_once_unwatched(tight):
    server = tight
    _, as_alice = await instructor(server, "Alice")
    async with as_alice:
        room, session_id = await record_session(server, as_alice, frames=9, close=False)
        opened = (await open_replay(server, session_id, as_alice)).json()
        assert isinstance(server.registry.get(opened["room"]), ReplayRoom)
        user = await watcher(server, opened)
        assert (await as_alice.post(f"/api/rooms/{room['room']}/close")).status_code == 200
        another = await as_alice.post("/api/rooms", json=SMALL)  # her one room: the replay's none
        assert another.status_code == 201, another.text
        room = another.json()
        await user.close()
        for _ in range(200):  # closed replay_linger_s after its watcher left
            if server.registry.get(opened["room"]) is None:
                break
            await asyncio.sleep(0.05)
        assert server.registry.get(opened["room"]) is None
        assert server.registry.get(room["room"]) is not None  # the live room is not touched
        again = (await open_replay(server, session_id, as_alice)).json()
        assert again["room"] == opened["room"] and not again["reused"]
        assert isinstance(server.registry.get(again["room"]), ReplayRoom)


@pytest.fixture
async def small_budget(settings):
    """A server whose rooms hold at most 1000 nodes together (a small box has 600)."""
    async with Server(dataclasses.replace(settings, max_server_nodes=1000)) as running:
        yield running


async def test_a_replay_past_the_servers_node_budget_is_refused(small_budget):
    server = small_budget
    _, session_id = await record_session(server, frames=9, close=False)
    refused = await open_replay(server, session_id)
    assert refused.status_code == 503 and refused.json()["detail"]["code"] == "too_many_nodes"
    assert server.registry.get(f"replay-{session_id}") is None
