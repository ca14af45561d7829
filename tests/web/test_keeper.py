"""web.keeper: rooms recorded, checkpointed, restored after a restart, closed when idle,
reopened; on a real store in a temporary directory, rooms driven in line on a fake clock."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import event, insert

from rooms import RoomRegistry, lattice_source
from rooms import checkpoint as checkpoints
from store import Store
from store import checkpoints as stored
from store import rooms as records
from store.schema import principals
from web.keeper import KeeperError, RoomKeeper
from web.room_bodies import lattice_spec, upload_spec
from web.settings import Settings

sys.path.insert(0, str(Path(__file__).parents[1] / "rooms"))
from driver import FakeClock, drain, join, request

SHAPE = (8, 5, 8)


class InLine:
    """A runner that runs nothing: the test runs the cycles (rooms.registry.RoomRunner)."""

    async def start(self, room) -> None:
        return None

    async def stop(self, room) -> None:
        return None


class Server:
    """What one server process holds: its store, registry and keeper (a restart makes another)."""

    def __init__(self, path: Path, clock: FakeClock, wall: FakeClock, **settings) -> None:
        values = {"checkpoint_interval_s": 1.0, "restart_grace_s": 60.0,
                  "room_idle_close_s": 600.0, **settings}  # fmt: skip
        self.settings = Settings(data_dir=str(path), demo_room_id="", **values)
        self.store = Store(path)
        self.registry = RoomRegistry(InLine(), clock, self.settings.max_rooms)
        self.keeper = RoomKeeper(self.registry, self.store.database, self.store.writer,
                                 self.store.data, self.settings, wall=wall)  # fmt: skip
        self.clock = clock

    def crash(self) -> None:
        """Stop without a checkpoint (what SIGKILL leaves: only what was committed)."""
        self.store.writer.flush()
        self.store.close()


def _principal(store: Store, owner: str) -> None:
    with store.database.engine.begin() as connection:
        connection.execute(insert(principals).values(
            id=owner, kind="instructor", name=owner, token_hash=owner * 8, created_at=0.0
        ))  # fmt: skip


@pytest.fixture
def clocks():
    return FakeClock(100.0), FakeClock(1_700_000_000.0)


@pytest.fixture
def server(tmp_path, clocks):
    server = Server(tmp_path, *clocks)
    _principal(server.store, "alice")
    yield server
    if server.store.writer._thread.is_alive():
        server.store.close()


async def _lattice_room(server: Server, owner: str = "alice", **options):
    spec = lattice_spec(SHAPE, 18, 0.004, "bottom")
    return await server.keeper.create(spec, lattice_source(SHAPE), options, None, owner)


def restored_hash(room, checkpoint) -> str:
    """The state hash of ``checkpoint`` restored on ``room``'s body, before the shell's own
    inputs after a restore (its dropped members leave their grabs)."""
    snapshot = checkpoints.decode(checkpoint.blob)
    return checkpoints.restore(room.source, room.config, snapshot).state_hash()


def _run(room, clock: FakeClock, seconds: float, keeper: RoomKeeper | None = None) -> None:
    """``seconds`` of the room's loop as web.room_loop runs it: cycles, or tending while idle."""
    end = clock.now + seconds
    while clock.now < end:
        if room.idle:
            room.tend(clock.now)
        else:
            room.run_cycle()
        if keeper is not None:
            keeper.on_boundary(room)
        clock.now += 1.0 / room.config.cycle_hz


def _pull(room, clock: FakeClock, keeper: RoomKeeper, seconds: float = 6.0):
    ana = join(room, "ana")
    drain(ana)
    top = int(np.argmax(room.source.model.node_rest_position[:, 1]))
    request(room, ana, "grab", seq=1, node=top)
    request(room, ana, "drag", seq=2, target_m=[0.0, 0.05, 0.0])
    _run(room, clock, seconds, keeper)
    return ana


async def test_a_new_room_is_recorded_with_what_rebuilds_it(server):
    room = await _lattice_room(server, depth=3)
    record = server.keeper.record(room.id)
    assert (record.owner_id, record.state, record.options) == ("alice", records.OPEN, {"depth": 3})
    assert record.source == {"kind": "lattice", "shape": list(SHAPE), "neighbours": 18,
                             "spacing_m": 0.004, "fixed": "bottom"}  # fmt: skip
    assert room.config.depth == 3 and room.owner_id == "alice"


async def test_a_changing_room_is_checkpointed_every_interval_and_a_still_one_is_not(server):
    room = await _lattice_room(server)
    clock = server.clock
    _pull(room, clock, server.keeper, seconds=2.1)
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        ticks = [c.tick for c in stored.room_checkpoints(connection, room.id)]
    assert len(ticks) == 3 and ticks == sorted(ticks, reverse=True)  # at 0, 1 and 2 s
    request(room, room.users[1].client, "release", seq=3)
    _run(room, clock, 15.0, server.keeper)  # it comes to rest, then nothing changes
    assert room.idle
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        newest = stored.room_checkpoints(connection, room.id)[0]
    _run(room, clock, 5.0, server.keeper)
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        assert stored.room_checkpoints(connection, room.id)[0].tick == newest.tick


async def test_after_a_crash_a_room_comes_back_at_its_last_checkpoint(tmp_path, server, clocks):
    room = await _lattice_room(server)
    _pull(room, server.clock, server.keeper, seconds=1.5)
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        last = stored.room_checkpoints(connection, room.id)[0]
    server.crash()

    again = Server(tmp_path, *clocks)
    restored = await again.keeper.restore_all()
    assert [r.id for r in restored] == [room.id]
    back = restored[0]
    assert back.core.tick == last.tick
    assert restored_hash(back, last) == last.state_hash
    assert all(user.grab is None for user in back.core.users.values())  # dropped: grabs end
    member = back.users[1]
    assert (member.name, member.role, member.client) == ("ana", "trainee", None)
    assert member.grace_s == 60.0
    resumed = join(back, "ana")  # the same person (their invitation), as web.access admits it
    assert resumed.user == 1 and back.users[1].client is resumed
    again.store.close()


async def test_a_closed_room_reopens_at_its_last_state(server):
    room = await _lattice_room(server)
    _pull(room, server.clock, server.keeper, seconds=0.5)
    position, tick = room.sim.state.node_position.copy(), room.core.tick
    assert await server.keeper.close(room.id)
    assert server.registry.get(room.id) is None
    assert server.keeper.record(room.id).state == records.CLOSED
    reopened = await server.keeper.reopen(room.id)
    assert reopened.core.tick == tick
    assert np.array_equal(reopened.sim.state.node_position, position)
    assert server.keeper.record(room.id).state == records.OPEN


async def test_a_deleted_room_is_gone_with_its_checkpoints(server):
    room = await _lattice_room(server)
    await server.keeper.checkpoint(room, force=True)
    assert await server.keeper.delete(room.id)
    assert server.keeper.record(room.id) is None
    with server.store.database.engine.connect() as connection:
        assert stored.room_checkpoints(connection, room.id) == []
    assert not await server.keeper.delete(room.id)


async def test_open_rooms_are_bounded_per_instructor_and_per_server(tmp_path, clocks):
    server = Server(tmp_path, *clocks, max_rooms=3, max_open_rooms_per_instructor=2)
    _principal(server.store, "alice")
    _principal(server.store, "bob")
    first = await _lattice_room(server)
    await _lattice_room(server)
    with pytest.raises(KeeperError, match="you have 2 rooms open") as refused:
        await _lattice_room(server)
    assert refused.value.code == "too_many_rooms"
    await _lattice_room(server, owner="bob")
    with pytest.raises(KeeperError, match="this server has 3 rooms open"):
        await _lattice_room(server, owner="bob")
    await server.keeper.close(first.id)
    await _lattice_room(server)  # a closed room frees its place
    server.store.close()


async def test_open_rooms_are_bounded_by_the_nodes_they_hold(tmp_path, clocks):
    nodes = int(np.prod(SHAPE))
    server = Server(tmp_path, *clocks, max_server_nodes=2 * nodes + 1)
    _principal(server.store, "alice")
    first = await _lattice_room(server)
    await _lattice_room(server)
    with pytest.raises(KeeperError, match=f"hold {2 * nodes} nodes") as refused:
        await _lattice_room(server)
    assert (refused.value.status, refused.value.code) == (503, "too_many_nodes")
    await server.keeper.close(first.id)
    await _lattice_room(server)
    server.store.close()


async def test_an_unreadable_checkpoint_falls_back_to_the_one_before(tmp_path, server, clocks):
    room = await _lattice_room(server)
    _pull(room, server.clock, server.keeper, seconds=1.2)
    server.store.writer.flush()
    with server.store.database.engine.begin() as connection:
        saved = stored.room_checkpoints(connection, room.id)
        newest, older = saved[0], saved[1]
        damaged = newest.blob[: len(newest.blob) // 2]
        stored.save_checkpoint(connection, stored.Checkpoint(
            room.id, newest.tick, newest.state_hash, newest.created_at, damaged))  # fmt: skip
    server.crash()
    again = Server(tmp_path, *clocks)
    (back,) = await again.keeper.restore_all()
    assert back.core.tick == older.tick
    again.store.close()


async def test_a_room_whose_mesh_went_missing_is_unavailable_and_harms_no_other(
    tmp_path, server, clocks
):
    good = await _lattice_room(server)
    digest = server.store.data.store_body(b"solid nothing\nendsolid nothing\n")
    spec = upload_spec(digest, "organ.stl", "m", "auto", "bottom")
    broken = await server.keeper.create(spec, lattice_source(SHAPE), {}, None, "alice")
    server.crash()
    server.store.data.body_path(digest).unlink()
    again = Server(tmp_path, *clocks)
    restored = await again.keeper.restore_all()
    assert [r.id for r in restored] == [good.id]
    assert "missing" in again.keeper.unavailable[broken.id]
    assert again.keeper.record(broken.id).state == records.OPEN  # kept for when it is fixed
    again.store.close()


async def test_a_room_no_one_joins_for_the_idle_time_is_closed(tmp_path, clocks):
    server = Server(tmp_path, *clocks, room_idle_close_s=30.0)
    _principal(server.store, "alice")
    room = await _lattice_room(server)
    ana = join(room, "ana")
    _run(room, server.clock, 40.0, server.keeper)
    assert await server.keeper.close_idle() == []  # someone is connected
    room.leave(ana, "left")
    _run(room, server.clock, 29.0, server.keeper)
    assert await server.keeper.close_idle() == []
    _run(room, server.clock, 2.0, server.keeper)
    assert await server.keeper.close_idle() == [room.id]
    assert server.keeper.record(room.id).state == records.CLOSED
    server.store.close()


async def test_a_full_disk_keeps_the_room_running_and_says_it_is_not_saved(server):
    room = await _lattice_room(server)
    await server.keeper.checkpoint(room, force=True)

    @event.listens_for(server.store.database.engine, "connect")
    def tiny(dbapi_connection, _record):
        dbapi_connection.execute("PRAGMA max_page_count = 1")

    server.store.database.engine.dispose()  # the writer's next connection is a tiny one
    _pull(room, server.clock, server.keeper, seconds=1.2)
    server.store.writer.flush()
    assert server.keeper.not_saved(room.id)
    assert room.core.tick > 0 and not room.closed


async def test_the_operators_rooms_reopen_past_the_per_instructor_limit(tmp_path, clocks):
    server = Server(tmp_path, *clocks, max_open_rooms_per_instructor=1)
    with server.store.database.engine.begin() as connection:
        connection.execute(insert(principals).values(
            id="op_1", kind="operator", name="operator", token_hash="o" * 64, created_at=0.0
        ))  # fmt: skip
    spec = lattice_spec(SHAPE, 18, 0.004, "bottom")
    rooms = [await server.keeper.create(spec, lattice_source(SHAPE), {}, None, "op_1",
                                        owner_is_operator=True) for _ in range(2)]  # fmt: skip
    await server.keeper.close(rooms[0].id)
    assert (await server.keeper.reopen(rooms[0].id)).id == rooms[0].id
    server.store.close()
