"""Joins into one room let through at a steady pace (issue 16 finding 5).

Each join costs the event loop its welcome and snapshot, and its place in the next ``roster``
to everyone in the room (SPEC §7.5; one ``user_joined`` each before protocol 7, n² messages
for a class of n): 300 at once stalled every other room on the server
(docs/performance/abuse.md). Joins into a room are admitted ``join_rate_per_s`` a second after
a burst of ``join_burst``; a join over the pace waits for its turn (inside its join deadline,
SPEC §1.5) instead of being refused, so a class still gets in, over seconds, and the server's
other rooms keep their frame rate.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable


class JoinGate:
    """The pace of joins into each room: ``rate`` a second after a burst of ``burst``."""

    def __init__(self, rate: float, burst: int, clock: Callable[[], float] = time.monotonic):
        if rate <= 0 or burst < 1:
            raise ValueError(f"join pace: expected rate > 0 and burst >= 1, got {rate}, {burst}")
        self.rate, self.burst, self.clock = float(rate), int(burst), clock
        #: Per room: the time (clock) at which its pace is next free, as a token bucket's
        #: theoretical arrival time (GCRA): a join may go when now >= it - burst / rate.
        self._free_at: dict[str, float] = {}

    def wait_s(self, room_id: str, limit_s: float = math.inf) -> float | None:
        """Seconds the next join into ``room_id`` waits for its turn (0: now), its turn taken;
        None, with no turn taken, if that is more than ``limit_s``."""
        now = self.clock()
        interval = 1.0 / self.rate
        free_at = max(self._free_at.get(room_id, now), now)
        wait = max(free_at - now - (self.burst - 1) * interval, 0.0)
        if wait > limit_s:
            return None
        self._free_at[room_id] = free_at + interval
        self._forget_idle(now)
        return wait

    def _forget_idle(self, now: float) -> None:
        """Drop the rooms whose pace is free again (a bounded table, whatever ids are tried)."""
        if len(self._free_at) > 64:
            self._free_at = {room: at for room, at in self._free_at.items() if at > now}
