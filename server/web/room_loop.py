"""Runs each room's cycles: an asyncio task on the event loop, its physics in a worker thread.

The room's cycle (:mod:`rooms.cycle`) says what a cycle does; this only waits. The physics runs
in the room's own thread so the event loop keeps serving sockets while the numba kernels run
without the GIL, and the sends due at a cycle's start go out while it runs
(docs/performance/server.md).
A call runs in line on the loop instead when web.physics_placement says so: when it costs less
than the hand-off, or when the room's hand-offs are slow and the call is small.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Awaitable, Callable
from typing import Any

from rooms import Room
from rooms.cycle import Physics
from rooms.failures import engine_failed
from rooms.material_changes import Offload
from tissue.simulation import StepReport

from .logs import RateLimitedLog
from .physics_placement import InlineBudget, Placement, PlacementLimits
from .physics_worker import PhysicsWorker

log = logging.getLogger("softroom.rooms")

#: How long a room's loop may take to stop when the room closes, s.
STOP_TIMEOUT_S = 5.0


def _nothing(_room: Room) -> Awaitable[None] | None:
    return None


class RoomLoops:
    """The loops of a registry's rooms (rooms.registry.RoomRunner). ``on_boundary(room)`` is
    called between cycles, the physics thread idle, and while an idle room is tended: the
    checkpoints' moment (web.keeper); what it returns, if anything, the room awaits before its
    next cycle (a large room's capture, copied on a thread)."""

    def __init__(
        self,
        failures: RateLimitedLog | None = None,
        on_boundary: Callable[[Room], Awaitable[None] | None] = _nothing,
        *,
        placement: PlacementLimits | None = None,
        stop_timeout_s: float = STOP_TIMEOUT_S,
    ) -> None:
        self._loops: dict[int, tuple[asyncio.Task, PhysicsWorker]] = {}
        #: A room's failing cycles: one line per room per interval (web.logs).
        self.failures = failures or RateLimitedLog(log)
        self.on_boundary = on_boundary
        self.placement = placement or PlacementLimits()
        #: The loop's time for calls in line because hand-offs are slow, over all its rooms.
        self.inline_budget = InlineBudget(self.placement.share)
        self.stop_timeout_s = stop_timeout_s

    async def start(self, room: Room) -> None:
        # A large body's material change has its model made off the loop (rooms.material_changes).
        room.materials.offload = offloader(asyncio.get_running_loop())
        worker = PhysicsWorker(asyncio.get_running_loop(), f"room-{room.id}")
        task = asyncio.create_task(self._run(room, worker), name=f"room-{room.id}")
        self._loops[id(room)] = (task, worker)

    async def stop(self, room: Room) -> None:
        if id(room) not in self._loops:
            return
        task, worker = self._loops.pop(id(room))
        try:
            await asyncio.wait_for(task, timeout=self.stop_timeout_s)
        except (TimeoutError, asyncio.CancelledError):
            task.cancel()
        # A loop cancelled in its physics call leaves the call running in the thread: wait for
        # it, or the room's engine (its assessor's samples) goes on after its session's end is
        # written (web.keeper.end_session).
        await worker.close()

    async def _run(self, room: Room, worker: PhysicsWorker) -> None:
        placement = Placement(self.placement, self.inline_budget)
        await _run(room, worker, placement, self.failures, self._boundary)

    def _boundary(self, room: Room) -> Awaitable[None] | None:
        try:
            return self.on_boundary(room)
        except Exception as error:  # a failing checkpoint must not stop the room
            self.failures.log(logging.ERROR, f"boundary {room.id}",
                              "room %s: checkpoint hook failed", room.id, error=error)  # fmt: skip
            return None


async def _run(
    room: Room,
    worker: PhysicsWorker,
    placement: Placement,
    failures: RateLimitedLog,
    boundary: Callable[[Room], Awaitable[None] | None],
) -> None:
    loop = asyncio.get_running_loop()
    woken = Waker(loop)
    room.on_input = woken.set
    restarted: float | None = None  # when an idle room's wait ended (_wait_for_input)
    while not room.closed:
        woken.clear()  # what comes from here on is for the next cycle
        plan, failed = None, False
        try:
            now = room.clock() if restarted is None else restarted
            restarted = None
            plan = room.plan_cycle(now)
            # A replay's seek (rooms.replay_cycle.ReplayPlan) runs in the worker too.
            seeking = getattr(plan, "seek", None) is not None
            if plan.ticks and not seeking and placement.in_line(plan.ticks, time.perf_counter()):
                room.send_due(plan, room.clock())  # first, as while the thread would run it
                physics, cpu_s = _cpu_timed((room.physics, plan))
                if not physics.failed:
                    placement.ran_in_line(plan.ticks, cpu_s)
                delay = _finish(room, plan, physics, failures)
            elif plan.ticks or seeking:
                brought = _BroughtBack(room, plan, placement, failures)
                running = worker.call(_cpu_timed, (room.physics, plan), then=brought)
                try:
                    room.send_due(plan, room.clock())
                except BaseException:
                    running.cancel()  # the cycle has failed: its result must not finish it
                    raise
                brought.handed = time.perf_counter()
                delay = await running
            else:
                room.send_due(plan, room.clock())
                delay = _finish(room, plan, _NO_PHYSICS, failures)
        except asyncio.CancelledError:
            raise
        except Exception as error:  # a bug in one cycle must not stop the room
            failed = True
            engine_failed(room, error)  # ... but freezes it after a few in a row
            failures.log(logging.ERROR, f"cycle {room.id}", "room %s: cycle failed", room.id,
                         error=error)  # fmt: skip
            # Not 0 when the plan failed: a cycle failing at once must not spin the event loop.
            cycle_s = 1.0 / room.config.cycle_hz
            delay = room.schedule.finish(plan, room.clock())[0] if plan is not None else cycle_s
        held = boundary(room)
        if held is not None:  # its capture, off the event loop: nothing steps the core meanwhile
            await held
        if room.idle:  # it costs nothing until something comes (issue 18)
            restarted = await _wait_for_input(room, woken, boundary)
            continue
        wait, on_input = room.wait_after(delay)
        # The next send or input, not every cycle (docs/decisions/room-wakes.md).
        if on_input and not failed:
            await woken.wait(wait)
        else:
            await asyncio.sleep(delay)


_NO_PHYSICS = Physics(StepReport(), None, {}, 0.0)


def _finish(room: Room, plan: Any, physics: Physics, failures: RateLimitedLog) -> float:
    """The cycle's end on the loop: commit and send (Room.finish_cycle); the wait after it."""
    if physics.error is not None:
        failures.log(logging.ERROR, f"physics {room.id}", "room %s: physics failed",
                     room.id, error=physics.error)  # fmt: skip
    return room.finish_cycle(plan, physics, room.clock())


class _BroughtBack:
    """A call handed to the thread, finished on the loop in the callback that brings its result
    (PhysicsWorker.call's ``then``): a pass before the room's task would, its share sent then."""

    __slots__ = ("failures", "handed", "placement", "plan", "room")

    def __init__(self, room: Room, plan: Any, placement: Placement, failures: RateLimitedLog):
        self.room, self.plan, self.placement, self.failures = room, plan, placement, failures
        self.handed = time.perf_counter()  # set again once the cycle's sends have gone out

    def __call__(self, timed: tuple[Physics, float]) -> float:
        physics, cpu_s = timed
        back, ticks = time.perf_counter(), self.plan.ticks
        if ticks and not physics.failed:
            self.placement.ran_in_thread(ticks, cpu_s, back - self.handed - cpu_s, back)
        return _finish(self.room, self.plan, physics, self.failures)


def _cpu_timed(call: tuple[Callable[[Any], Physics], Any]) -> tuple[Physics, float]:
    """A room's physics call and its thread's CPU time in it: its cost, which waits for a core
    or the interpreter lock do not inflate as they do its wall time (web.physics_placement)."""
    physics, plan = call
    started = time.thread_time()
    return physics(plan), time.thread_time() - started


def offloader(loop: asyncio.AbstractEventLoop) -> Offload:
    """rooms.material_changes' offload: the work on the loop's default executor, its end told
    on the loop (None when it raised: the room's handler then makes it, and answers the error)."""

    def offload(work: Callable[[], Any], done: Callable[[Any], None]) -> None:
        def finished(future: asyncio.Future) -> None:
            failed = future.cancelled() or future.exception() is not None
            done(None if failed else future.result())

        loop.run_in_executor(None, work).add_done_callback(finished)

    return offload


class Waker:
    """An event a loop waits on with a timeout at the cost of one future and one timer (an
    ``asyncio.wait_for`` makes a task per wait, and the room waits 30 to 200 times a second)."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        self.loop = loop
        self.is_set = False
        self._waiter: asyncio.Future | None = None

    def set(self) -> None:
        self.is_set = True
        if self._waiter is not None and not self._waiter.done():
            self._waiter.set_result(True)

    def clear(self) -> None:
        self.is_set = False

    async def wait(self, timeout_s: float) -> bool:
        """Until :meth:`set` (True; at once if it was) or ``timeout_s`` (False)."""
        if self.is_set:
            return True
        if timeout_s <= 0:
            await asyncio.sleep(0)  # others run, as after a zero sleep
            return self.is_set
        waiter = self._waiter = self.loop.create_future()
        timer = self.loop.call_later(timeout_s, _time_out, waiter)
        try:
            return await waiter
        finally:
            timer.cancel()
            self._waiter = None


def _time_out(waiter: asyncio.Future) -> None:
    if not waiter.done():
        waiter.set_result(False)


async def _wait_for_input(
    room: Room, woken: Waker, boundary: Callable[[Room], Awaitable[None] | None]
) -> float:
    """Until an input comes or the room closes, tending it every ``idle_poll_s``; the time its
    schedule restarted at, which the woken cycle is planned at: a clock read after it would
    find the physics a few microseconds behind and catch up a cycle before applying what came
    (docs/decisions/pong-at-the-boundary.md)."""
    woken.clear()
    while not woken.is_set and not room.closed:
        if not await woken.wait(room.config.idle_poll_s):
            room.tend(room.clock())
            held = boundary(room)
            if held is not None:
                await held
    now = room.clock()
    room.schedule.restart(now)
    return now
