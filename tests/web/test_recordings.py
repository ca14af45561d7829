"""web.recordings through web.keeper: every open room records its session into the store; a
session ends, with its assessment, when the room closes or the server stops; one cut off by a
crash reads back up to its last whole chunk and says so; each restore, reopen starts another;
what was recorded replays with every hash matching. On a real store, rooms driven in line."""

from __future__ import annotations

import itertools

import kept
import pytest
from kept import Server, add_principal, close_if_open, lattice_room, pull, run

from rooms.assessment import SAMPLE_TICKS
from rooms.inputs import Requested
from rooms.replayer import Replayer
from store import recordings as stored
from web.recordings import engine_version, load_recording


@pytest.fixture
def clocks():
    return kept.clocks()


@pytest.fixture
def server(tmp_path, clocks):
    server = Server(tmp_path, *clocks, record_keyframe_interval_s=2.0)
    add_principal(server.store, "alice")
    yield server
    close_if_open(server)


def _sessions(server: Server, room_id: str) -> list[stored.SessionRecord]:
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        return stored.list_sessions(connection, room_id)


def _load(server: Server, session_id: str):
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        return load_recording(connection, session_id)


def _users(server: Server, session_id: str) -> list[stored.SessionUser]:
    with server.store.database.engine.connect() as connection:
        return stored.list_session_users(connection, session_id)


class Scores:
    """What rooms.assessment's Assessor offers the keeper (its result), until it lands."""

    def result(self) -> dict:
        return {"trainees": [{"user": 1, "name": "ana"}], "duration_s": 3.0}


async def test_a_rooms_session_is_recorded_and_replays_with_every_hash_matching(server):
    room = await lattice_room(server)
    pull(room, server.clock, server.keeper, seconds=4.5)
    room.core.assessor = Scores()
    final_hash, final_tick = room.core.state_hash(), room.core.tick
    assert await server.keeper.close(room.id)
    (session,) = _sessions(server, room.id)
    assert session.id.startswith("s-") and len(session.id) == 14
    assert (session.owner_id, session.start_tick, session.end_tick) == ("alice", 0, final_tick)
    assert session.complete and session.ended_at is not None
    assert session.assessment == Scores().result()
    assert session.engine == engine_version() and session.options["physics_hz"] == 1000.0
    assert [(u.user, u.name, u.role, u.person) for u in _users(server, session.id)] == [
        (1, "ana", "trainee", "trainee:ana")]  # fmt: skip
    record, recording = _load(server, session.id)
    assert record == session and recording.complete
    ticks = [k.tick for k in recording.keyframes]
    assert len(ticks) == 3 and all(2000 <= b - a < 2010 for a, b in itertools.pairwise(ticks))
    assert any(isinstance(e, Requested) and e.message.type == "drag" for e in recording.inputs)
    replayer = Replayer(room.source, recording, room.config)
    replayer.seek(recording.end_tick)
    assert replayer.core.state_hash() == final_hash
    replayer.seek(0)
    while not replayer.at_end:
        replayer.advance(1500)
    assert replayer.mismatch_tick is None and replayer.checked_tick == final_tick


async def test_a_session_cut_off_by_a_crash_reads_to_its_last_whole_chunk(tmp_path, server, clocks):
    room = await lattice_room(server)
    pull(room, server.clock, server.keeper, seconds=3.3)
    server.crash()  # what was committed, no end
    clocks[1].now += 60.0
    again = Server(tmp_path, *clocks)
    (back,) = await again.keeper.restore_all()
    run(back, again.clock, 0.1, again.keeper)
    cut, now = _sessions(again, room.id)[::-1]
    assert not cut.complete and cut.ended_at is None
    assert 3000 <= cut.end_tick <= room.core.tick
    _, recording = _load(again, cut.id)
    assert recording.truncated and recording.end_tick == cut.end_tick
    replayer = Replayer(back.source, recording, back.config)
    replayer.seek(recording.end_tick)
    assert replayer.truncated and replayer.mismatch_tick is None
    assert replayer.checked_tick == recording.end_tick
    assert now.start_tick >= 3000 and not now.complete  # the restored room's, running
    assert [u.name for u in _users(again, now.id)] == ["ana"]  # in the checkpoint: present
    again.store.close()


async def test_a_stopping_server_ends_every_session_and_a_reopen_starts_another(server):
    room = await lattice_room(server)
    pull(room, server.clock, server.keeper, seconds=1.2)
    await server.keeper.close(room.id)
    reopened = await server.keeper.reopen(room.id)
    run(reopened, server.clock, 1.1, server.keeper)
    await server.keeper.shutdown()
    second, first = _sessions(server, room.id)
    assert first.complete and second.complete and second.start_tick == first.end_tick
    assert second.started_at >= first.started_at
    # each session is assessed from its own start (docs/decisions/assessment.md)
    assert first.assessment["start_tick"] == 0
    assert first.assessment["end_tick"] == first.end_tick // SAMPLE_TICKS * SAMPLE_TICKS
    assert second.assessment["start_tick"] == second.start_tick


async def test_a_deleted_rooms_sessions_remain(server):
    room = await lattice_room(server)
    pull(room, server.clock, server.keeper, seconds=1.2)
    assert await server.keeper.delete(room.id)
    (session,) = _sessions(server, room.id)
    assert session.complete and session.source["kind"] == "lattice"


async def test_quiet_says_whether_a_boundary_would_write_nothing(server):
    """web.keeper asks this alone on most cycles: a room's chunk due is never quiet."""
    room = await lattice_room(server)
    sessions = server.keeper.sessions
    assert sessions.quiet("no-such-room")  # not recorded: nothing to write
    ana = kept.join(room, "ana")
    top = int(room.source.model.node_rest_position[:, 1].argmax())
    kept.request(room, ana, "grab", seq=1, node=top)
    kept.request(room, ana, "drag", seq=2, target_m=[0.0, 0.05, 0.0])  # the tissue moves
    seen = set()
    for _ in range(round(2.5 * room.config.cycle_hz)):  # hashes due every 1 s of room time
        room.run_cycle()
        quiet, chunks = sessions.quiet(room.id), sessions._recorders[room.id][1].chunks
        sessions.boundary(room)
        wrote = sessions._recorders[room.id][1].chunks != chunks
        assert quiet != wrote
        seen.add(quiet)
        server.clock.now += 1.0 / room.config.cycle_hz
    assert seen == {True, False}
