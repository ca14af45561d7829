"""When a room's loop advances and sends: a pure planner over an injected ``now``.

Two clocks (Colyseus): the physics clock advances ``ticks_per_cycle`` ticks a cycle, on absolute
deadlines, so time is kept whatever the network does; the send clock is due every 1/send_hz. A
send's state comes from a cycle of SHARE_TICKS ticks that ends on the send's due time (the cycle
before it is cut to fit), so sends keep their rate and a request that makes the send's cycle is
in the frame one tick of physics later (docs/decisions/room-core.md). A late loop advances up
to CATCH_UP_CYCLES cycles in one physics call, and one more than ``max_catch_up_s`` behind drops
the debt (the achieved physics rate says so).
"""

from __future__ import annotations

from dataclasses import dataclass

from .config import RoomConfig

#: Ticks of the cycle whose state a send carries: one, so a request that makes it is in the
#: frame after one tick of physics.
SHARE_TICKS = 1

#: Most cycles one physics call advances when the loop is late: each call's handoff to the
#: worker and the engine's glue cost as much as a small scene's physics
#: (docs/decisions/catch-up-cycles.md).
CATCH_UP_CYCLES = 4


@dataclass(frozen=True)
class Plan:
    """One cycle: ``span`` ticks of the physics clock, of which ``ticks`` are simulated (none
    while frozen); ``share``: quantise the state after them for the send due at their end;
    ``send_now``: a send is due now, with the state already shared; ``stats_now``: the same for
    the stats."""

    span: int
    ticks: int
    share: bool
    send_now: bool
    stats_now: bool


class Schedule:
    """The deadlines of one room's loop (module docstring); every time is s on one clock."""

    def __init__(self, config: RoomConfig, now: float) -> None:
        self.send_s, self.stats_s = 1 / config.send_hz, 1 / config.stats_hz
        self.tick_s, self.cycle_ticks = 1 / config.physics_hz, config.ticks_per_cycle
        self.share_ticks = min(SHARE_TICKS, self.cycle_ticks)
        self.max_catch_up_s = config.max_catch_up_s
        self.next_cycle, self.next_send, self.next_stats = (
            now,
            now + self.send_s,
            now + self.stats_s,
        )

    def restart(self, now: float) -> None:
        """The loop waited for input (an idle room): its deadlines start again from ``now``,
        owing nothing (the room's clock paused meanwhile)."""
        self.next_cycle, self.next_send = now, now + self.send_s
        self.next_stats = max(self.next_stats, now)

    def plan(self, now: float, frozen: bool) -> Plan:
        """The cycle that starts at ``now``."""
        sending = now >= self.next_send
        late = int((now - self.next_cycle) / (self.cycle_ticks * self.tick_s))
        span = self.cycle_ticks * min(1 + max(late, 0), CATCH_UP_CYCLES)
        share = False
        if not frozen:
            to_send = round((self.next_send - self.next_cycle) / self.tick_s)  # ticks to it
            if not sending and 0 < to_send <= span + self.share_ticks:
                # Leave exactly share_ticks for the send's own cycle, or be it.
                span = to_send - self.share_ticks if to_send > self.share_ticks else to_send
            share = not sending and self.next_cycle + (span + 0.5) * self.tick_s >= self.next_send
        return Plan(span, 0 if frozen else span, share, sending, self.stats_due(now))

    def stats_due(self, now: float) -> bool:
        """Whether the stats are due at ``now`` (then the next are due a period later)."""
        if now < self.next_stats:
            return False
        self.next_stats = max(self.next_stats + self.stats_s, now)
        return True

    def sent(self, now: float) -> None:
        """A send went out at ``now``: the next is due a period after the last due time, but
        never sooner than half a period from now (a late send does not bunch the next)."""
        self.next_send = max(self.next_send + self.send_s, now + self.send_s / 2)

    def finish(self, plan: Plan, now: float) -> tuple[float, bool]:
        """The cycle ``plan`` ended at ``now``: (seconds to wait for the next, whether the
        loop fell more than ``max_catch_up_s`` behind and dropped the debt)."""
        self.next_cycle += plan.span * self.tick_s
        delay = self.next_cycle - now
        if delay < -self.max_catch_up_s:
            self.next_cycle = now
            return 0.0, True
        return max(delay, 0.0), False
