"""The runner of rooms' cycles (web.room_loop): a real asyncio loop and worker thread."""

import asyncio
import time

import wire
from rooms import Admission, RoomConfig, RoomRegistry, lattice_source
from web.room_loop import RoomLoops


async def _until(condition, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        await asyncio.sleep(0.01)


def _join(room):
    return room.join(wire.Join(
        seq=1, room=room.id, role="trainee", credentials="checked by web.access",
        protocol=max(wire.SUPPORTED_VERSIONS), client="ana",
    ), Admission("ana", "inv_ana", "trainee"))  # fmt: skip


async def test_an_idle_room_costs_under_half_a_percent_of_a_core_and_wakes_on_input():
    registry = RoomRegistry(RoomLoops(), time.monotonic)
    room = await registry.create(lattice_source((10, 6, 10)), RoomConfig(idle_poll_s=0.5))
    try:
        client = _join(room)

        def write_all():  # a transport that keeps up
            while client.outbox:
                client.written(client.outbox[0])

        client.on_ready = write_all
        write_all()
        assert room.core.log is None  # a served room keeps no input log in memory
        await _until(lambda: room.idle)
        await asyncio.sleep(0.1)  # the cycle that made it idle may still be finishing
        cycles, cpu, wall = room.stats.cycles, time.process_time(), time.monotonic()
        await asyncio.sleep(3.0)
        share = (time.process_time() - cpu) / (time.monotonic() - wall)
        assert share < 0.005, f"an idle room took {share:.2%} of a core"
        assert room.stats.cycles == cycles  # no cycle ran
        grab = wire.decode_control('{"type":"grab","seq":2,"node":59}', "client")
        room.submit(client, grab)
        await _until(lambda: room.core.users[client.user].grab is not None, timeout=2.0)
        await _until(lambda: room.stats.cycles > cycles and not room.idle, timeout=2.0)
    finally:
        await registry.close(room.id)


async def test_closing_an_idle_room_wakes_and_stops_its_loop():
    registry = RoomRegistry(RoomLoops(), time.monotonic)
    room = await registry.create(lattice_source((10, 6, 10)), RoomConfig(idle_poll_s=60.0))
    await _until(lambda: room.idle)
    # A loop left to its 60 s poll would make the registry wait its 5 s stop timeout.
    await asyncio.wait_for(registry.close(room.id), timeout=2.0)
    assert room.id not in registry.rooms and room.closed


async def test_a_room_whose_cycle_keeps_failing_freezes_itself_and_does_not_spin():
    registry = RoomRegistry(RoomLoops(), time.monotonic)
    room = await registry.create(lattice_source((10, 6, 10)), RoomConfig(max_engine_failures=5))
    try:
        client = _join(room)
        room.submit(client, wire.decode_control('{"type":"grab","seq":2,"node":59}', "client"))
        await _until(lambda: room.core.users[client.user].grab is not None)

        def broken(plan, now):
            raise RuntimeError("a bug in the sends")

        room.send_due = broken
        await _until(lambda: room.frozen)
        assert room.stats.engine_failures >= 5 and "5 cycles in a row" in room.failures.reason
        failures = room.stats.engine_failures
        await asyncio.sleep(0.2)  # its failing cycles wait a cycle each, not 0 s
        assert room.stats.engine_failures - failures <= 0.2 * room.config.cycle_hz + 5
    finally:
        await registry.close(room.id)
