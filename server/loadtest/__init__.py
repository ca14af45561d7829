"""softroom's load tester: many scripted users against one server, measured for operators
(issue 8). ``softroom loadtest`` runs it; ``softroom bench capacity`` steps it up against a
server it starts itself (:mod:`loadtest.capacity`).

Clients are asyncio ``websockets`` connections speaking the wire protocol through :mod:`wire`.
Trainees join, grab upward-facing surface nodes, drag them along a smooth loop at a set rate,
release, pause, re-grab; a share of grabs aims at a node another user holds and is refused
(``grab_refused`` ``node_locked``); they read a state frame's header, and their contact node's
entry while a drag waits to show it, not every position. Observers watch: they ack every frame
and ping every 5 s, read only a state frame's header and skip ``forces`` messages undecoded (the
server's work is the same). They run in a process of their own (``--observer-processes``,
default 1; :mod:`loadtest.observers`), so that reading every observer's frames does not delay
the trainees' clock, which the latency figures would include.
Every client acks every state frame it receives, as the browser client does.

**Latency, defined.** The protocol echoes no drag seq in state frames, so each drag is followed
on the same connection by a ``ping``. The server queues a ``ping`` behind the requests before
it and answers ``pong`` at the cycle boundary that applies them, with ``server_time_s`` that
boundary's simulation time (SPEC §7.4; rooms.room.Room.pong), so every state computed after the
drag has a later ``time_s`` and none before it does. A drag sent at local time t0 is
*reflected* by the first state frame (delta or snapshot) that arrives after that pong with
``time_s`` > ``server_time_s``; its latency is the arrival time of that frame minus t0 (both on
this process's ``perf_counter`` clock, so no clock sync is needed). Frames are in order
(SPEC §1.4) and the pong is queued before any such frame, so the pong is always known first.
(Until session 30 the pong was answered on arrival with the latest shared state's time, so a
frame of a cycle running when the drag came, or of any cycle a late loop ran before applying
it, counted as reflecting it: the figure read low, by a send period and at load by seconds;
docs/performance/abuse.md, "The tail".) A second figure, the *visible*
latency, is the first such frame that also carries the dragged contact node (it moved by more
than the delta threshold); drags whose grab ended before that are left out of it.

Counts: drags sent, deltas (and snapshots) received, grabs refused, errors (error messages by
code, failed connects and joins, undecodable frames; the ``node_locked`` error that accompanies
our own refusal is counted as the refusal), disconnects (connections the server closed before we
did, by close code). Bytes are WebSocket message payloads as received, the same thing the server
counts as written. The load generator's own event-loop lag is reported: when it is large the
client, not the server, limits the figures.

Rooms are created through ``POST /api/rooms`` and closed at the end, or existing rooms are
joined from the JSON the server answered when they were created (``--rooms-json``).

Targets: only the URL given, and only loopback unless explicitly allowed (:mod:`loadtest.target`).
"""

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .run import LoadConfig, LoadTestError, run_load
    from .script import Script
    from .target import RemoteTargetError, Target, is_loopback

#: Loaded on first use (PEP 562), so that ``softroom --help`` does not load httpx and websockets
#: to register ``softroom loadtest`` (:mod:`loadtest.command`).
_EXPORTS = {
    "LoadConfig": ".run",
    "LoadTestError": ".run",
    "run_load": ".run",
    "Script": ".script",
    "RemoteTargetError": ".target",
    "Target": ".target",
    "is_loopback": ".target",
}


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'loadtest' has no attribute {name!r}")
    return getattr(import_module(_EXPORTS[name], __name__), name)


__all__ = [
    "LoadConfig",
    "LoadTestError",
    "RemoteTargetError",
    "Script",
    "Target",
    "is_loopback",
    "run_load",
]
