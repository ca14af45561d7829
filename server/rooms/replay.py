"""A room's core run again from its input log (:mod:`rooms.inputs`), with no clock.

The same starting state and log give the same state at every tick however the ticks are grouped
into calls: :func:`replay` takes ``ticks_per_call`` to show it (tests/rooms/test_core.py), and
a recording's replay (issue 19) will seek with it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from .core import RoomCore
from .inputs import Input


def replay(
    core: RoomCore,
    entries: Sequence[Input],
    end_tick: int,
    *,
    ticks_per_call: int = 1,
    on_tick: Callable[[RoomCore], None] | None = None,
) -> RoomCore:
    """Apply ``entries`` to ``core`` at their ticks, advancing between them up to ``end_tick``.

    ``on_tick(core)`` is called at every tick the core reaches, once the entries of that tick
    are applied (before its physics). ValueError for a log whose ticks go back, or that goes on
    past a freeze no later entry lifts.
    """
    if ticks_per_call < 1:
        raise ValueError(f"ticks_per_call: expected >= 1, got {ticks_per_call}")
    index = 0
    while True:
        while index < len(entries) and entries[index].tick == core.tick:
            core.apply(entries[index])
            index += 1
        core.take_outputs()
        if index < len(entries) and entries[index].tick < core.tick:
            raise ValueError(f"log entry {index} is for tick {entries[index].tick}, before now")
        if on_tick is not None:
            on_tick(core)
        target = entries[index].tick if index < len(entries) else end_tick
        if core.tick >= target:
            return core
        if core.frozen:
            if index < len(entries):
                raise ValueError(f"log entry {index} is for tick {target}, the room is frozen")
            return core
        core.advance(min(ticks_per_call, target - core.tick))
