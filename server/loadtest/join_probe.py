"""The probe loadtest.join_cost runs inside a served process (exec'd by a ``sitecustomize`` on
its ``PYTHONPATH``, so a baseline revision's server carries it too): each thread's CPU, and
the CPU of the join path's stages, in the thread that runs them, written as JSON to the file
``SOFTROOM_JOIN_PROBE`` names whenever the process gets SIGUSR1.

Stages (synchronous functions, timed by their own thread's CPU clock): the join's decode
(``wire.decode_control``), the admission (``Access.admit``, on the executor), the welcome
(``Room.join``: the welcome, the snapshot, queued), the writes (``Sender._write_batch``), the
roster's flushes, the leave (``Room.leave`` and ``leave_now``). Measurement only: never
imported by the server.
"""

from __future__ import annotations

import json
import os
import re
import signal
import sys
import threading
import time
from collections import defaultdict

_CPU: dict[str, float] = defaultdict(float)
_CALLS: dict[str, int] = defaultdict(int)


def _timed(stage: str, function):
    def timed(*args, **kwargs):
        started = time.thread_time()
        try:
            return function(*args, **kwargs)
        finally:
            _CPU[stage] += time.thread_time() - started
            _CALLS[stage] += 1

    timed.__wrapped__ = function  # type: ignore[attr-defined]
    return timed


def _patch() -> None:
    import rooms.room
    import rooms.roster
    import web.access
    import web.sender
    import wire

    wire.decode_control = _timed("decode", wire.decode_control)
    access = web.access.Access
    access.admit = _timed("admit", access.admit)
    room = rooms.room.Room
    room.join = _timed("welcome", room.join)
    room.leave = _timed("leave", room.leave)
    rooms.room.leave_now = _timed("leave", rooms.room.leave_now)
    roster = rooms.roster.Roster
    roster.flush = _timed("roster", roster.flush)
    sender = web.sender.Sender
    sender._write_batch = _timed("write", sender._write_batch)


def _threads() -> dict[str, float]:
    """CPU seconds by thread, the loop's (the main thread's) as "loop", the others by their
    name without its number ("asyncio" for the default executor's)."""
    out: dict[str, float] = defaultdict(float)
    for thread in threading.enumerate():
        if thread.ident is None:
            continue
        try:
            cpu = time.clock_gettime(time.pthread_getcpuclockid(thread.ident))
        except OSError:
            continue
        name = (
            "loop"
            if thread is threading.main_thread()
            else re.sub(r"[-_][0-9a-f]+$", "", thread.name)
        )
        out[name] += cpu
    return out


def _dump(path: str) -> None:
    data = {"at": time.monotonic(), "process": time.process_time(), "threads": _threads(),
            "stages": dict(_CPU), "calls": dict(_CALLS)}  # fmt: skip
    with open(path + ".part", "w") as out:
        json.dump(data, out)
    os.replace(path + ".part", path)


def install() -> None:
    path = os.environ.get("SOFTROOM_JOIN_PROBE")
    if not path or "serve" not in sys.orig_argv:
        return
    _patch()
    signal.signal(signal.SIGUSR1, lambda _signal, _frame: _dump(path))


install()
