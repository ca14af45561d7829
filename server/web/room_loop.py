"""Runs each room's cycles: an asyncio task on the event loop, its physics in a worker thread.

The room (:mod:`rooms.room`) says what a cycle does; this only waits. The physics runs in the
room's own thread so the event loop keeps serving sockets while the numba kernels run without
the GIL, and the sends due at a cycle's start go out while it runs (docs/performance/server.md).
A call whose measured cost is under ``inline_physics_s`` runs in line on the loop instead: the
handoff to the thread costs the loop more than such a call (docs/performance/server.md, "The
physics handoff"); a big room's calls never do, so it never blocks the loop.
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Awaitable, Callable
from typing import Any

from rooms import Room
from rooms.failures import engine_failed
from rooms.material_changes import Offload
from rooms.room import Physics
from tissue.simulation import StepReport

from .logs import RateLimitedLog
from .physics_worker import PhysicsWorker

log = logging.getLogger("softroom.rooms")

#: How long a room's loop may take to stop when the room closes, s.
STOP_TIMEOUT_S = 5.0
#: A physics call expected to take less than this, s, runs in line on the event loop: about
#: what the handoff to the thread costs the loop, so a call in line never costs it more
#: (web.settings.Settings.inline_physics_s; docs/performance/server.md, "The physics handoff").
INLINE_PHYSICS_S = 1e-4
#: Weight of the latest call in a room's running cost per tick (PhysicsCost).
COST_WEIGHT = 0.25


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
        inline_physics_s: float = INLINE_PHYSICS_S,
        stop_timeout_s: float = STOP_TIMEOUT_S,
    ) -> None:
        if not inline_physics_s >= 0:
            raise ValueError(f"inline_physics_s: expected seconds >= 0, got {inline_physics_s!r}")
        self._loops: dict[int, tuple[asyncio.Task, PhysicsWorker]] = {}
        #: A room's failing cycles: one line per room per interval (web.logs).
        self.failures = failures or RateLimitedLog(log)
        self.on_boundary = on_boundary
        self.inline_physics_s = inline_physics_s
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
        cost = PhysicsCost(self.inline_physics_s)
        await _run(room, worker, cost, self.failures, self._boundary)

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
    cost: PhysicsCost,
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
            # A replay's seek (rooms.replay_room.ReplayPlan) runs in the worker too.
            seeking = getattr(plan, "seek", None) is not None
            if plan.ticks and not seeking and cost.in_line(plan.ticks):
                room.send_due(plan, room.clock())  # first, as while the thread would run it
                physics = room.physics(plan)
            else:
                working = plan.ticks or seeking
                running = worker.call(room.physics, plan) if working else None
                room.send_due(plan, room.clock())
                physics = await running if running is not None else _NO_PHYSICS
            if plan.ticks and not physics.failed:
                cost.measured(plan.ticks, physics.compute_s)
            if physics.error is not None:
                failures.log(logging.ERROR, f"physics {room.id}", "room %s: physics failed",
                             room.id, error=physics.error)  # fmt: skip
            delay = room.finish_cycle(plan, physics, room.clock())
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


def offloader(loop: asyncio.AbstractEventLoop) -> Offload:
    """rooms.material_changes' offload: the work on the loop's default executor, its end told
    on the loop (None when it raised: the room's handler then makes it, and answers the error)."""

    def offload(work: Callable[[], Any], done: Callable[[Any], None]) -> None:
        def finished(future: asyncio.Future) -> None:
            failed = future.cancelled() or future.exception() is not None
            done(None if failed else future.result())

        loop.run_in_executor(None, work).add_done_callback(finished)

    return offload


class PhysicsCost:
    """A room's physics calls' running cost per tick, s, and so whether the next call of
    ``ticks`` is expected under ``inline_s`` (module docstring); unknown until the first call
    (run in the thread) is measured."""

    def __init__(self, inline_s: float) -> None:
        self.inline_s = inline_s
        self.per_tick_s = math.inf

    def in_line(self, ticks: int) -> bool:
        return ticks * self.per_tick_s < self.inline_s

    def measured(self, ticks: int, seconds: float) -> None:
        per_tick = seconds / ticks
        if math.isinf(self.per_tick_s):
            self.per_tick_s = per_tick
        else:
            self.per_tick_s += COST_WEIGHT * (per_tick - self.per_tick_s)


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
