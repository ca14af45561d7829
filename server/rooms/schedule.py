"""When a room's loop advances and sends: a pure planner over an injected ``now``.

Two clocks (Colyseus): the physics clock advances ``ticks_per_cycle`` ticks a cycle, on absolute
deadlines, so time is kept whatever the network does; the send clock is due every 1/send_hz. A
send's state comes from a cycle of SHARE_TICKS ticks that ends on the send's due time (the cycle
before it is cut to fit), so sends keep their rate and a request that makes the send's cycle is
in the frame one tick of physics later (docs/decisions/room-core.md); a send found due by a late
wake, its tick within the call's reach, is shared from that call and goes out after it
(docs/decisions/late-share.md). A late loop advances up
to CATCH_UP_CYCLES cycles in one physics call, and one more than ``max_catch_up_s`` behind drops
the debt (the achieved physics rate says so).

With ``wake_ticks`` (RoomConfig.ticks_per_wake), the loop need not wake every cycle: it sleeps
until :meth:`Schedule.wake_in` says (the next send's share cycle, the stats, or ``wake_ticks``
behind) or an input comes, and a cycle planned then advances, in one call, the whole cycles up to
the first boundary at or after ``now``, as many as a loop woken every cycle would have run; the
send's cycle is the same call's last tick. An input is then applied at the boundary it would
have waited for (docs/decisions/room-wakes.md).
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

#: Cycles before a send's share cycle at which a loop woken only for its sends and inputs
#: wakes to catch its physics up, so that the call whose share the send carries, which ends
#: the frame's wait, is at most these cycles and the share's tick, not the whole send period
#: (docs/decisions/drags-in-the-call.md).
PRE_SHARE_CYCLES = 2

#: Two times this far apart, in ticks, are one boundary (a clock's rounding, not a lag).
SAME_TIME_TICKS = 1e-3


@dataclass(frozen=True)
class Plan:
    """One cycle: ``span`` ticks of the physics clock, of which ``ticks`` are simulated (none
    while frozen); ``share``: quantise the state after them for the send due at their end;
    ``send_now``: a send is due now, with the state already shared; ``stats_now``: the same for
    the stats; ``forces``: measure the reaction forces after the ticks (a loop woken only for
    its sends and inputs needs them only from a call that reaches a send's share cycle)."""

    span: int
    ticks: int
    share: bool
    send_now: bool
    stats_now: bool
    forces: bool = True


class Schedule:
    """The deadlines of one room's loop (module docstring); every time is s on one clock."""

    def __init__(self, config: RoomConfig, now: float, wake_ticks: int = 0) -> None:
        self.send_s, self.stats_s = 1 / config.send_hz, 1 / config.stats_hz
        self.tick_s, self.cycle_ticks = 1 / config.physics_hz, config.ticks_per_cycle
        self.share_ticks = min(SHARE_TICKS, self.cycle_ticks)
        #: Ticks one call may advance: a loop woken only for its sends and inputs (wake_ticks)
        #: covers a send period in one call; else a late loop's CATCH_UP_CYCLES.
        self.wake_ticks = int(wake_ticks)
        self.max_cycles = max(CATCH_UP_CYCLES, self.wake_ticks // self.cycle_ticks)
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
        """The cycle that starts at ``now``; none (span 0) when the physics is at the boundary
        at or after ``now`` already (a loop woken by an input between two boundaries)."""
        sending = now >= self.next_send
        if self.wake_ticks and self.next_cycle - now > SAME_TIME_TICKS * self.tick_s:
            return Plan(0, 0, False, sending, self.stats_due(now))
        # A lag of whole cycles less a clock's rounding is those cycles: else a loop called
        # once a cycle, one cycle behind, would stay behind and never apply its inputs.
        late = int((now - self.next_cycle) / (self.cycle_ticks * self.tick_s)
                   + SAME_TIME_TICKS / self.cycle_ticks)  # fmt: skip
        span = self.cycle_ticks * min(1 + max(late, 0), self.max_cycles)
        share = False
        if not frozen:
            to_send = round((self.next_send - self.next_cycle) / self.tick_s)  # ticks to it
            if not sending and 0 < to_send <= span + self.share_ticks:
                # Leave exactly share_ticks for the send's own cycle, or be it; a loop woken
                # at (or past) the share cycle's start runs it in this same call.
                early = self._share_start() - now > SAME_TIME_TICKS * self.tick_s
                at_share = self.wake_ticks and not early
                cut = to_send > self.share_ticks and not at_share
                span = to_send - self.share_ticks if cut else to_send
            share = not sending and self.next_cycle + (span + 0.5) * self.tick_s >= self.next_send
            if sending and 0 < to_send <= span:
                # A wake a timer's millisecond late still shares the send's own tick, after what
                # came before it; the send goes out after this call (docs/decisions/late-share.md).
                span, share, sending = to_send, True, False
        end = self.next_cycle + span * self.tick_s  # a late send's forces: the last such call's
        forces = not self.wake_ticks or end + SAME_TIME_TICKS * self.tick_s >= self._share_start()
        return Plan(span, 0 if frozen else span, share, sending, self.stats_due(now), forces)

    def lags(self, now: float) -> bool:
        """Whether a loop woken only for its sends and inputs has physics behind ``now``: then
        it catches up to the boundary at or after ``now`` before applying what came, which a
        loop woken every cycle would have applied there (rooms.cycle.Cycle.at_boundary)."""
        return bool(self.wake_ticks) and now - self.next_cycle > SAME_TIME_TICKS * self.tick_s

    def input_ticks(self, now: float, frozen: bool) -> int:
        """Ticks past the physics' boundary (``next_cycle``) of the boundary a loop woken every
        cycle applies an input that comes at ``now`` at: the first at or after ``now``, its
        cycles cut before each send's share cycle as :meth:`plan` cuts them (0 when the
        physics is there already, or frozen: its tick does not move). What a request that waits
        for the next physics call is stamped with (docs/decisions/drags-in-the-call.md)."""
        ahead = (now - self.next_cycle) / self.tick_s - SAME_TIME_TICKS
        if frozen or ahead <= 0:
            return 0
        cycle, share = self.cycle_ticks, self.share_ticks
        ticks, send = 0, self.next_send
        send_tick = round((send - self.next_cycle) / self.tick_s)  # once per send, not per cycle
        while ticks < ahead:
            to_send = send_tick - ticks
            if to_send <= 0:  # the next send's cycles, a period later
                send += self.send_s
                send_tick = round((send - self.next_cycle) / self.tick_s)
            elif to_send <= cycle + share:
                ticks += to_send - share if to_send > share else to_send
            else:
                ticks += cycle
        return ticks

    def _share_start(self) -> float:
        return self.next_send - self.share_ticks * self.tick_s

    def wake_in(self, now: float, frozen: bool) -> float:
        """Seconds a loop woken only for its sends and inputs may wait for an input, at
        ``now``: until PRE_SHARE_CYCLES before the next send's share cycle (if its physics is
        behind that), then until that cycle starts (a frozen room's send itself), the stats
        are due, or the physics would lag ``wake_ticks`` (module docstring)."""
        send = self.next_send if frozen else self._share_start()
        before = send - PRE_SHARE_CYCLES * self.cycle_ticks * self.tick_s
        if not frozen and self.next_cycle < before and now < before:
            send = before  # the period's catch-up first: the share's own call stays short
        lag = (self.wake_ticks - self.cycle_ticks) * self.tick_s
        return max(0.0, min(send, self.next_stats, self.next_cycle + lag) - now)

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
