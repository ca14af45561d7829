"""The runner of rooms' cycles (web.room_loop): a real asyncio loop and worker thread."""

import asyncio
import threading
import time

import pytest

import wire
from rooms import Admission, Room, RoomConfig, RoomRegistry, lattice_source
from rooms.inputs import Requested
from web.app import warm_up_kernels
from web.physics_placement import PlacementLimits
from web.room_loop import RoomLoops

#: Every call handed to the room's thread.
THREAD_ALWAYS = PlacementLimits(inline_s=0.0, share=0.0)


@pytest.fixture(scope="module", autouse=True)
def _kernels_compiled():
    """As the app before it serves (docs/decisions/warm-kernels.md): with an empty numba cache
    a room's first grab compiles for seconds inside its call, past a test's wait for it."""
    warm_up_kernels()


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
        # The grab's own call: its first in a process may load or compile kernels.
        await _until(lambda: room.stats.cycles > cycles and not room.idle)
    finally:
        await registry.close(room.id)


class _SlowClock:
    """The monotonic clock, a step later at every read: two reads are never one boundary
    (rooms.schedule.SAME_TIME_TICKS), as on a busy event loop."""

    def __init__(self, step_s: float = 1e-5) -> None:
        self.step_s, self.reads = step_s, 0

    def __call__(self) -> float:
        self.reads += 1
        return time.monotonic() + self.reads * self.step_s


async def test_an_idle_rooms_first_request_is_applied_at_the_tick_it_idled_at():
    room = Room("r1", lattice_source((10, 6, 10)), RoomConfig(idle_poll_s=60.0),
                clock=_SlowClock(), log=[])  # fmt: skip
    loops = RoomLoops()
    client = _join(room)
    client.on_ready = lambda: client.written_all(list(client.outbox))
    client.on_ready()
    await loops.start(room)
    try:
        await _until(lambda: room.idle)
        await asyncio.sleep(0.1)  # the cycle that made it idle may still be finishing
        tick, cycles = room.core.tick, room.stats.cycles
        room.submit(client, wire.Ping(seq=2, time_s=0.0))  # answered at once, no wake
        _grab(room, client, seq=3)
        await _until(lambda: room.stats.cycles > cycles)
        [grab] = [e for e in room.core.log if isinstance(e, Requested) and e.message.seq == 3]
        assert grab.tick == tick  # not after a catch-up cycle: its wake is its boundary
    finally:
        room.dispose()
        await loops.stop(room)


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


def _grab(room, client, seq=2):
    room.submit(client, wire.decode_control(f'{{"type":"grab","seq":{seq},"node":59}}', "client"))


def _loop_task(room) -> asyncio.Task:
    return next(t for t in asyncio.all_tasks() if t.get_name() == f"room-{room.id}")


async def test_a_room_stopped_past_its_timeout_waits_for_the_physics_call_still_running():
    # In the thread always, and a stop that times out at once.
    loops = RoomLoops(placement=THREAD_ALWAYS, stop_timeout_s=1e-3)
    registry = RoomRegistry(loops, time.monotonic)
    room = await registry.create(lattice_source((10, 6, 10)))
    entered, release, finished = threading.Event(), threading.Event(), []
    physics = room.physics

    def held(plan):
        entered.set()
        release.wait()
        result = physics(plan)
        finished.append(plan)
        return result

    room.physics = held
    try:
        _grab(room, _join(room))
        assert await asyncio.to_thread(entered.wait, 10.0)
        loop_task = _loop_task(room)
        closing = asyncio.create_task(registry.close(room.id))
        await asyncio.wait({loop_task})  # cancelled at the stop timeout, in its physics call
        for _ in range(20):  # more of the loop's steps than the rest of a stop takes
            await asyncio.sleep(0)
        assert not closing.done() and not finished  # the stop waits for the call
    finally:
        release.set()  # else the thread, and pytest's exit, wait for ever
    await closing
    assert finished


@pytest.mark.parametrize(("inline_s", "on_the_loop"), [(1.0, True), (0.0, False)])
async def test_cheap_physics_calls_run_on_the_loop_the_others_in_the_thread(inline_s, on_the_loop):
    limits = PlacementLimits(inline_s=inline_s, share=0.0)
    threads = await _threads_of_calls(limits, 5)
    # The first call is measured in the thread; the cheap ones after it run in line.
    assert threads[0] is not threading.main_thread()
    assert (threading.main_thread() in threads[1:]) is on_the_loop
    assert all(t is not threading.main_thread() for t in threads[1:]) is not on_the_loop


async def test_a_room_whose_hand_offs_are_slow_runs_its_calls_in_line():
    # Only slow hand-offs (a thread's call waiting 20 ms without CPU) bring a call in line.
    limits = PlacementLimits(inline_s=0.0, slow_handoff_s=5e-3, slow_call_s=1.0, share=1.0)
    # A hand-off that waited, as for a core or the interpreter lock.
    threads = await _threads_of_calls(limits, 10, thread_wait_s=0.02)
    assert threads[0] is not threading.main_thread()
    assert threading.main_thread() in threads[1:]


async def _threads_of_calls(limits, calls: int, thread_wait_s: float = 0.0) -> list:
    """The threads a grabbed room's first ``calls`` physics calls ran in, each call in the
    room's thread waiting ``thread_wait_s`` without CPU first."""
    registry = RoomRegistry(RoomLoops(placement=limits), time.monotonic)
    room = await registry.create(lattice_source((10, 6, 10)))
    threads, physics = [], room.physics

    def noted(plan):
        threads.append(threading.current_thread())
        if thread_wait_s and threads[-1] is not threading.main_thread():
            time.sleep(thread_wait_s)
        return physics(plan)

    room.physics = noted
    try:
        _grab(room, _join(room))
        await _until(lambda: len(threads) >= calls)
    finally:
        await registry.close(room.id)
    return threads


async def test_a_room_awaits_what_its_boundary_hands_it_before_it_goes_on():
    # web.keeper hands a large room's capture, copied on a thread: nothing may step the core
    # until it is done, while the event loop goes on.
    release, boundaries = asyncio.Event(), []

    def on_boundary(room):
        boundaries.append(room.tick)
        return release.wait() if len(boundaries) == 2 else None

    registry = RoomRegistry(RoomLoops(on_boundary=on_boundary), time.monotonic)
    room = await registry.create(lattice_source((6, 4, 6)), RoomConfig(idle_poll_s=0.01))
    try:
        await _until(lambda: len(boundaries) == 2)
        for _ in range(20):  # an idle room tends and reaches a boundary every 10 ms
            await asyncio.sleep(0.01)
        assert len(boundaries) == 2  # held at the second
        release.set()
        await _until(lambda: len(boundaries) > 2)
    finally:
        await registry.close(room.id)


async def test_a_served_rooms_large_material_change_is_made_on_another_thread():
    registry = RoomRegistry(RoomLoops(), time.monotonic)
    config = RoomConfig(material_thread_min_nodes=1)  # every body counts as large
    room = await registry.create(lattice_source((6, 4, 6)), config)
    try:
        teacher = room.join(wire.Join(
            seq=1, room=room.id, role="instructor", credentials="checked by web.access",
            protocol=max(wire.SUPPORTED_VERSIONS), client="teacher",
        ), Admission("teacher", "inv_teacher", "instructor"))  # fmt: skip
        before = room.sim.model
        material = wire.object_from_dict("material", {
            "young_modulus_pa": 4000.0, "poisson_ratio": 0.45, "retardation_time_s": 0.0,
            "relaxation_ratio": 0.0, "relaxation_time_s": 0.1, "stiffening": 0.0,
        })  # fmt: skip
        room.submit(teacher, wire.SetMaterial(seq=2, material=material))
        assert not room.inbox  # held: its model is being made on the executor
        await _until(lambda: room.sim.model is not before)
        assert room.core.material.young_modulus == 4000.0
    finally:
        await registry.close(room.id)
