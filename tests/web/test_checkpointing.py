"""web.checkpointing: a running room checkpointed every interval while it changes, not while
it is still, and a write that fails said as not saved; on a real store in a temporary
directory, rooms driven in line on a fake clock (tests/web/kept.py)."""

from __future__ import annotations

import kept
import pytest
from kept import Server, add_principal, close_if_open, lattice_room, pull, request, run
from sqlalchemy import event

from store import checkpoints as stored


@pytest.fixture
def clocks():
    return kept.clocks()


@pytest.fixture
def server(tmp_path, clocks):
    server = Server(tmp_path, *clocks)
    add_principal(server.store, "alice")
    yield server
    close_if_open(server)


async def test_a_changing_room_is_checkpointed_every_interval_and_a_still_one_is_not(server):
    room = await lattice_room(server)
    clock = server.clock
    pull(room, clock, server.keeper, seconds=2.1)
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        ticks = [c.tick for c in stored.room_checkpoints(connection, room.id)]
    assert len(ticks) == 3 and ticks == sorted(ticks, reverse=True)  # at 0, 1 and 2 s
    request(room, room.users[1].client, "release", seq=3)
    run(room, clock, 15.0, server.keeper)  # it comes to rest, then nothing changes
    assert room.idle
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        newest = stored.room_checkpoints(connection, room.id)[0]
    run(room, clock, 5.0, server.keeper)
    server.store.writer.flush()
    with server.store.database.engine.connect() as connection:
        assert stored.room_checkpoints(connection, room.id)[0].tick == newest.tick


async def test_a_still_room_is_not_captured_again_until_a_tick_or_an_input(server):
    """Its tick and inputs the same as at its last write, its state is too: the event loop
    pays no capture (a 64³ room's is its largest steady cost on the loop)."""
    room = await lattice_room(server)
    keeper, clock = server.keeper, server.clock
    room.core.frozen = True  # no ticks from here on

    def boundary():
        clock.now += server.settings.checkpoint_interval_s
        taken = keeper.checkpointer.boundary(room, clock.now, keeper.sessions.applied(room.id))
        server.store.writer.flush()
        return taken

    assert boundary() is not None  # the first: nothing written yet
    assert boundary() is None
    kept.join(room, "ben")
    room.tend(clock.now)  # the join applied: an input at the same tick
    assert boundary() is not None
    assert boundary() is None
    room.core.frozen = False  # as rooms.failures sets it, with no input
    assert boundary() is not None
    assert keeper.checkpointer.boundary(room, clock.now + 99.0) is not None  # no count: captured


async def test_a_full_disk_keeps_the_room_running_and_says_it_is_not_saved(server):
    room = await lattice_room(server)
    await server.keeper.checkpoint(room, force=True)

    @event.listens_for(server.store.database.engine, "connect")
    def tiny(dbapi_connection, _record):
        dbapi_connection.execute("PRAGMA max_page_count = 1")

    server.store.database.engine.dispose()  # the writer's next connection is a tiny one
    pull(room, server.clock, server.keeper, seconds=1.2)
    server.store.writer.flush()
    assert server.keeper.checkpointer.failed(room.id) and server.keeper.not_saved(room.id)
    assert room.core.tick > 0 and not room.closed


async def test_quiet_says_due_would_say_no(server):
    """web.keeper asks this alone on most cycles (an unknown room is never quiet: its first
    boundary may be due)."""
    room = await lattice_room(server)
    checkpointer, clock = server.keeper.checkpointer, server.clock
    assert not checkpointer.quiet("no-such-room", clock.now)
    seen = set()
    for _ in range(40):
        clock.now += 0.3
        quiet = checkpointer.quiet(room.id, clock.now)
        due = checkpointer.due(room, clock.now)
        assert not (quiet and due)
        seen.add((quiet, due))
    assert seen == {(True, False), (False, True)}  # a room that changed: due at each interval
    checkpointer.start(room.id)  # kept again from scratch (a reopen): due at its next boundary
    assert not checkpointer.quiet(room.id, clock.now)
