"""A session's assessment for the reports (web.assessments): the kept one with the facts the
reports name it by, else a re-scoring of its recording by replay."""

import asyncio

import numpy as np
import pytest
from sqlalchemy import update
from wsclient import Server, User, top_node

from store import recordings as stored
from store.schema import sessions
from web.assessments import Assessments, body_name, with_session_facts


@pytest.mark.parametrize(
    ("source", "name"),
    [
        ({"kind": "phantom", "name": "liver"}, "liver"),
        (
            {"kind": "lattice", "shape": [10, 6, 10]},
            "lattice 10\N{MULTIPLICATION SIGN}6\N{MULTIPLICATION SIGN}10",
        ),
        ({"kind": "upload", "filename": "kidney.stl"}, "uploaded kidney.stl"),
        ({}, "unknown body"),
    ],
)
def test_the_body_is_named_as_a_person_would(source, name):
    assert body_name(source) == name


def test_the_facts_are_the_sessions_and_each_trainee_gets_their_person():
    record = stored.SessionRecord(
        id="s-1", room_id="ward", owner_id="ins_1", source={"kind": "phantom", "name": "liver"},
        material=None, options={}, engine="e", started_at=100.0, start_tick=0, end_tick=10,
        ended_at=110.0, complete=True,
    )  # fmt: skip
    users = [
        stored.SessionUser(2, "Ana", "trainee", "inv_a"),
        stored.SessionUser(3, "Bo", "trainee"),
    ]
    assessment = {
        "duration_s": 10.0,
        "trainees": [{"user": 2, "name": "Ana"}, {"user": 3, "name": "Bo"}],
    }
    shown = with_session_facts(assessment, record, users)
    assert {k: shown[k] for k in ("session", "room", "organ", "started_at", "ended_at")} == {
        "session": "s-1",
        "room": "ward",
        "organ": "liver",
        "started_at": 100.0,
        "ended_at": 110.0,
    }
    assert [t.get("person") for t in shown["trainees"]] == ["inv_a", None]
    assert "person" not in assessment["trainees"][0]  # the kept dict is left as it was


async def _pulled_session(server: Server) -> tuple[str, User]:
    """A lattice room's session in which Ana grasps and pulls for about a second."""
    created = await server.create_room({"lattice": {"shape": [10, 6, 10]}, "room": "ward-5"})
    rest = server.registry.get("ward-5").source.model.node_rest_position[top_node()]
    ana = await User(server, created, name="Ana").connect()
    await ana.request("grab", node=top_node())
    for step in range(1, 9):
        await ana.request("drag", target_m=(rest + np.array([0.0, 0.001 * step, 0.0])).tolist())
        await ana.wait_frames(4)
    await ana.wait_frames(45)  # past the room's first second: a chunk with the pull is written
    server.app.state.store.writer.flush()
    (session,) = (await server.admin.get("/api/rooms/ward-5/sessions")).json()
    return session["session"], ana


async def test_a_rescoring_by_replay_equals_the_live_assessment(server):
    session_id, ana = await _pulled_session(server)
    await ana.close()
    assert (await server.admin.post("/api/rooms/ward-5/close")).status_code == 200
    server.app.state.store.writer.flush()
    assessments = Assessments(server.app.state.store, server.settings)
    with server.app.state.store.database.engine.connect() as connection:
        record = stored.get_session(connection, session_id)
    live = record.assessment
    rescored = await asyncio.to_thread(assessments.rescore, session_id)
    replay = rescored.pop("replay")
    assert rescored == live and live["trainees"][0]["metrics"]["grasps"] == 1
    assert replay["mismatch_tick"] is None and not replay["truncated"]
    assert 0 < replay["checked_tick"] <= record.end_tick  # every recorded hash it passed


async def test_a_running_session_is_reported_by_replay_and_not_kept(server):
    session_id, ana = await _pulled_session(server)
    shown = (await server.admin.get(f"/api/sessions/{session_id}/report.json")).json()
    assert shown["replay"]["by"] == "replay" and shown["replay"]["mismatch_tick"] is None
    assert shown["trainees"][0]["name"] == "Ana" and shown["trainees"][0]["metrics"]["grasps"] == 1
    server.app.state.store.writer.flush()
    with server.app.state.store.database.engine.connect() as connection:
        assert stored.get_session(connection, session_id).assessment is None  # it goes on
    await ana.close()


async def test_a_session_that_cannot_be_replayed_has_no_assessment(server):
    assessments = Assessments(server.app.state.store, server.settings)
    assert await asyncio.to_thread(assessments, "s-none") is None


async def test_a_session_that_ended_without_one_is_rescored_and_kept(server):
    session_id, ana = await _pulled_session(server)
    await ana.close()
    assert (await server.admin.post("/api/rooms/ward-5/close")).status_code == 200
    store = server.app.state.store
    forget = update(sessions).where(sessions.c.id == session_id).values(assessment=None)
    store.writer.submit(lambda c: c.execute(forget)).result()  # as a session cut off has none
    shown = await asyncio.to_thread(Assessments(store, server.settings), session_id)
    assert shown["replay"]["by"] == "replay" and shown["session"] == session_id
    store.writer.flush()
    with store.database.engine.connect() as connection:
        kept = stored.get_session(connection, session_id).assessment
    # Kept as rooms.assessment gives it: the facts are added as it is read, not stored.
    assert kept["replay"] == shown["replay"] and "session" not in kept
    assert kept["trainees"][0]["metrics"] == shown["trainees"][0]["metrics"]
