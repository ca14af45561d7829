"""Observers in processes of their own, so that watching does not slow the trainees' clock.

Every scripted client of a run shares one event loop unless told otherwise, and with a hundred
observers that loop wakes late (it reads every observer's frames), which the trainees' latency
figures then include: the load generator, not the server, would set the p99
(docs/decisions/observer-processes.md). :class:`ObserverProcesses` runs the observers of a run in
``processes`` spawned children instead, each with its own loop, and gives back stand-ins that
the report reads like the clients of this process.

The children keep the run's clock: ``time.perf_counter`` is CLOCK_MONOTONIC on Linux, the same
in every process, so the parent's ``clock0`` and window times mean the same instants there. A
child counts what its observers saw at the window's start and end (the parent does the same for
its own clients at those instants) and reports at the end, over a pipe:

    parent → child: ("go", t_window, t_end, deadline)   after every child said ("joined", ok)
    parent → child: ("stop",)                          after the window
    child → parent: ("done", first, end, connected, final, disconnected, lags)
"""

from __future__ import annotations

import asyncio
import contextlib
import multiprocessing
import time
from dataclasses import dataclass

from .client import Counters, ScriptedClient

#: How long the parent waits for a child to start and join its observers, s.
JOIN_TIMEOUT_S = 120.0
#: How long it waits for a child's report after the window, s.
REPORT_TIMEOUT_S = 60.0


@dataclass
class ObserverSpec:
    """One observer to run: its room id, credential and client name."""

    room: str
    credential: str
    name: str


@dataclass
class RemoteObserver:
    """What a child reported of one observer, read by the report like a ScriptedClient."""

    room: str
    name: str
    counters: Counters
    disconnected: tuple[int | None, str] | None
    connected: bool


class ObserverProcesses:
    """The observers of a run in ``processes`` children (module docstring)."""

    def __init__(self, specs: list[ObserverSpec], processes: int, ws_url: str,
                 compression: str | None, clock0: float) -> None:  # fmt: skip
        self.specs = specs
        context = multiprocessing.get_context("spawn")  # no copy of this loop's state
        shares = [share for k in range(processes) if (share := specs[k::processes])]
        self.shares = shares
        self.pipes = []
        self.children = []
        for share in shares:
            parent_end, child_end = context.Pipe()
            child = context.Process(
                target=observe, args=(child_end, share, ws_url, compression, clock0),
                name="softroom-observers", daemon=True,
            )  # fmt: skip
            child.start()
            child_end.close()
            self.pipes.append(parent_end)
            self.children.append(child)
        self.first: list[Counters] = []
        self.end: list[Counters] = []
        self.end_connected: list[bool] = []
        self.lags: list[float] = []

    async def joined(self) -> None:
        """Until every child has joined its observers (or JOIN_TIMEOUT_S)."""
        for pipe in self.pipes:
            if not await asyncio.to_thread(pipe.poll, JOIN_TIMEOUT_S):
                raise TimeoutError("an observer process did not join in time")
            pipe.recv()

    def go(self, t_window: float, t_end: float, deadline: float) -> None:
        for pipe in self.pipes:
            pipe.send(("go", t_window, t_end, deadline))

    async def finish(self) -> list[RemoteObserver]:
        """Stop the children and collect their observers, in the order of ``specs`` per child
        (``shares`` order); the window counts land in ``first``, ``end``, ``end_connected``."""
        observers: list[RemoteObserver] = []
        for pipe in self.pipes:
            with contextlib.suppress(OSError):
                pipe.send(("stop",))
        for pipe, share, child in zip(self.pipes, self.shares, self.children, strict=True):
            report = None
            if await asyncio.to_thread(pipe.poll, REPORT_TIMEOUT_S):
                with contextlib.suppress(EOFError, OSError):
                    report = pipe.recv()
            if report is None:  # a child that died: its observers count as disconnected
                report = _lost(len(share))
            _, first, end, connected, final, disconnected, lags = report
            self.first += first
            self.end += end
            self.end_connected += connected
            self.lags += lags
            observers += [
                RemoteObserver(s.room, s.name, counters, gone, alive)
                for s, counters, gone, alive in zip(share, final, disconnected, connected,
                                                    strict=True)
            ]  # fmt: skip
            await asyncio.to_thread(child.join, 10)
            if child.is_alive():
                child.kill()
            pipe.close()
        return observers


def _lost(count: int) -> tuple:
    """The report of a child that died before it reported: errors and disconnects."""
    lost = Counters()
    lost.errors["observer_process_lost"] += 1
    gone = (None, "observer process lost")
    return ("done", [lost] * count, [lost] * count, [False] * count, [lost] * count,
            [gone] * count, [])  # fmt: skip


def observe(pipe, share: list[ObserverSpec], ws_url: str, compression: str | None,
            clock0: float) -> None:  # fmt: skip
    """A child's body (module docstring)."""
    asyncio.run(_observe(pipe, share, ws_url, compression, clock0))


async def _observe(pipe, share, ws_url, compression, clock0) -> None:
    from .own_delays import QuietCollector
    from .run import _loop_lag, start_clients

    clients = [ScriptedClient(ws_url, s.room, s.credential, s.name, clock0,
                              compression=compression) for s in share]  # fmt: skip
    stop, go = asyncio.Event(), asyncio.Event()
    tasks, joined = start_clients(clients, stop, go)
    lags: list[float] = []
    lag_task = asyncio.create_task(_loop_lag(stop, lags))
    first = end = None
    connected: list[bool] = []
    quiet = QuietCollector()
    try:
        with contextlib.suppress(TimeoutError):  # those that failed count their errors
            await asyncio.wait_for(asyncio.gather(*(e.wait() for e in joined)), JOIN_TIMEOUT_S)
        quiet.start()  # what the joins made lives to the end (loadtest.own_delays)
        pipe.send(("joined",))
        _, t_window, t_end, deadline = await asyncio.to_thread(pipe.recv)
        for client in clients:
            client.deadline = deadline
        go.set()
        await _sleep_until(clock0 + t_window)
        first = [c.counters.copy() for c in clients]
        await _sleep_until(clock0 + t_end)
        end = [c.counters.copy() for c in clients]
        connected = [c.connected for c in clients]
        await asyncio.to_thread(pipe.recv)  # ("stop",)
    finally:
        stop.set()
        await asyncio.gather(*tasks, return_exceptions=True)
        lag_task.cancel()
        quiet.stop()
    final = [c.counters for c in clients]
    pipe.send(("done", first or final, end or final, connected or [False] * len(clients), final,
               [c.disconnected for c in clients], lags))  # fmt: skip
    pipe.close()


async def _sleep_until(instant: float) -> None:
    await asyncio.sleep(max(instant - time.perf_counter(), 0.0))
