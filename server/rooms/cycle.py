"""A room's cycle: what happens between two boundaries, as three steps any driver runs.

:meth:`Cycle.plan` (a boundary: apply what came, say what this cycle does), :meth:`Cycle.physics`
(the physics; a worker thread may run it, so it only advances and copies what the loop needs)
and :meth:`Cycle.finish` (commit it, send the share it made), with :meth:`Cycle.send_due` for the
sends due at the cycle's start, made while the physics runs, and :meth:`Cycle.wait_after`, how
long the loop then sleeps. The web runner (:mod:`web.room_loop`) runs them through the room's
methods of the same names with the physics in a thread; a test runs them in line with a fake
clock (:meth:`Cycle.run`). The clock is the room's (docs/decisions/room-core.md).

The steps are the same for every kind of room; what a cycle applies, plans, advances and commits
is a hook (Colyseus' room hooks): this class's are a live room's, over its
:class:`rooms.core.RoomCore`; a replay overrides them with its replayer's
(:class:`rooms.replay_cycle.ReplayCycle`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from tissue.simulation import StepReport

from . import deferred
from .delivery import deliver, tell_roster
from .delta import Shared
from .failures import engine_failed
from .figures import send_stats
from .outputs import Send
from .schedule import Plan

if TYPE_CHECKING:
    from .room import Room

#: What :meth:`Cycle.advance` returns: the step's report, each grab's reaction force (None: not
#: measured this call) and the state quantised for the send (None: not this call).
Advanced = tuple[StepReport, dict[int, np.ndarray] | None, Shared | None]


@dataclass
class Physics:
    """What one cycle's physics produced (:meth:`Cycle.physics`)."""

    report: StepReport
    shared: Shared | None
    #: None: not measured this cycle (Plan.forces).
    forces: dict[int, np.ndarray] | None
    compute_s: float
    failed: bool = False
    #: What made it fail; the loop logs it, rate-limited (web.room_loop).
    error: Exception | None = None


class Cycle:
    """The cycle of ``room``; see the module docstring. Its hooks are the methods after
    :meth:`run`."""

    def __init__(self, room: Room) -> None:
        self.room = room
        #: Entries of the inbox that were waiting when the last cycle, one catching a late loop
        #: up, ended: the next cycle applies them (:meth:`at_boundary`; room-wakes.md).
        self.due = 0
        self.catching_up = False
        #: The lazy requests the physics call planned applies inside its ticks (rooms.deferred).
        self.in_call: list[deferred.InCall] = []
        #: (user, engine contact) of the grabs at the boundary, whose reaction forces the
        #: physics measures.
        self.contacts: list[tuple[int, int]] = []

    # --- the steps ------------------------------------------------------------------------------

    def plan(self, now: float) -> Plan:
        """A cycle boundary at ``now``: apply what came, then say what this cycle does."""
        room = self.room
        self.at_boundary(now)
        plan = self.next_plan(now)
        if plan.send_now and room.latest.tick != room.core.tick:
            # Frozen, paused, or no cycle quantised for this send: the engine is idle here.
            room.broadcast.latest = room.share_state()
        self.before_physics(plan)
        return plan

    def physics(self, plan: Plan) -> Physics:
        """The cycle's physics (a worker thread may run it): advance, then copy what the loop
        needs, the forces and, when ``plan.share``, the state quantised for the send."""
        clock = self.room.clock
        start = clock()
        if not self.works(plan):
            return Physics(StepReport(), None, {}, 0.0)
        try:
            report, forces, shared = self.advance(plan)
        except Exception as error:  # a failing engine must not take the loop with it
            return Physics(StepReport(), None, {}, clock() - start, failed=True, error=error)
        return Physics(report, shared, forces, clock() - start)

    def send_due(self, plan: Plan, now: float) -> None:
        """The sends due at the cycle's start (the physics may be running meanwhile)."""
        if plan.send_now:
            self.send(now)
        if plan.stats_now:
            self.with_stats(now)

    def finish(self, plan: Plan, physics: Physics, now: float) -> float:
        """The physics is done at ``now``: commit it, send the share it made; returns the
        seconds to wait before the next cycle."""
        room = self.room
        if physics.failed:
            self.on_failure(plan, physics, now)
        elif self.works(plan):
            self.commit(plan, physics, now)
        delay, dropped = room.schedule.finish(plan, room.clock())
        room.stats.dropped_debt += dropped
        if self.catching_up:  # what came until now is due at the boundary it reached
            self.due = len(room.inbox)
        return delay

    def wait_after(self, delay: float) -> tuple[float, bool]:
        """(seconds, whether an input ends the wait) the loop waits after a cycle whose
        :meth:`finish` said ``delay``: a loop woken every cycle sleeps ``delay``; else it waits
        for an input until the schedule's next due work, at once if requests came during the
        cycle (rooms.schedule)."""
        room = self.room
        if not room.schedule.wake_ticks:
            return delay, False
        wakes = deferred.wakes_the_loop(room)
        wait = 0.0 if wakes else room.schedule.wake_in(room.clock(), room.core.frozen)
        return wait, True

    def run(self) -> float:
        """One whole cycle in line (tests, tools): plan, physics, sends; the wait after it."""
        clock = self.room.clock
        plan = self.plan(clock())
        physics = self.physics(plan)
        self.send_due(plan, clock())
        return self.finish(plan, physics, clock())

    def send(self, now: float) -> None:
        """Send the shared state to every open client (rooms.broadcast)."""
        room = self.room
        room.broadcast.send_states(room.open_clients(), now, room.stats)
        room.schedule.sent(now)

    # --- the hooks: a live room's ---------------------------------------------------------------

    def at_boundary(self, now: float) -> None:
        """Apply what came, and the deadlines on wall time. A loop whose physics lags ``now``
        (it slept past boundaries, rooms.schedule) first catches up to the boundary at or after
        ``now``, where a loop woken every cycle would have applied what came since; the next
        cycle, at once, applies it."""
        room = self.room
        lagging = room.schedule.lags(now)
        if not lagging:
            room._apply_inbox(now)
        elif self.due:  # came before the last catch-up ended: due where it did, late or not
            room._apply_inbox(now, self.due)  # (else a loop always late never applies them)
        room._expire(now)  # at every wake: one woken only for its sends is always behind
        self.due, self.catching_up = 0, lagging
        if room.roster.due(now):  # SPEC §7.5: at most once per roster_interval_s
            room.roster.flush(room.open_clients(), now)

    def next_plan(self, now: float) -> Plan:
        """What the cycle starting at ``now`` advances and sends (rooms.schedule)."""
        return self.room.schedule.plan(now, self.room.core.frozen)

    def before_physics(self, plan: Plan) -> None:
        """What the physics reads from the boundary: the grabs' contacts, and the lazy requests
        due inside its ticks (rooms.deferred)."""
        room = self.room
        self.contacts = room.core.contacts()
        self.in_call = deferred.take_for_call(room, plan.ticks) if plan.ticks else []

    def works(self, plan: Plan) -> bool:
        """Whether ``plan`` has physics to run (and, done, to commit)."""
        return plan.ticks > 0

    def advance(self, plan: Plan) -> Advanced:
        """The physics itself (a worker thread may run it): the core's ticks, with the moves of
        the lazy requests inside them, not yet committed (:meth:`commit`)."""
        room, core = self.room, self.room.core
        report = core.step_physics(plan.ticks, deferred.moves(self.in_call))
        sim = room.sim
        forces = {user: sim.reaction_force(c) for user, c in self.contacts} if plan.forces else None
        shared = None
        if plan.share:
            tick = core.tick + plan.ticks
            shared = room.broadcast.share(tick, tick * core.tick_s, sim.state.node_position)
        return report, forces, shared

    def with_stats(self, now: float) -> None:
        """The stats are due at ``now``: the roster first, since the stats name every client's
        user."""
        tell_roster(self.room, now)
        send_stats(self.room, now)

    def commit(self, plan: Plan, physics: Physics, now: float) -> None:
        """The physics ran: log its ticks, answer its pings, take its forces and share, tell
        its breaches, and send the share right after its physics, late or not."""
        room = self.room
        in_call, self.in_call = self.in_call, []
        room.failures.succeeded()
        room.core.commit_ticks(plan.ticks, physics.report, deferred.moves(in_call))
        deferred.answer_pings(room, in_call)  # before the send of this call's share
        if physics.shared is not None:
            room.broadcast.latest = physics.shared
        if physics.forces is not None:  # else measured at the next send's call
            room.broadcast.forces = {
                u: (float(f[0]), float(f[1]), float(f[2])) for u, f in physics.forces.items()
                if room._holds_grab(u)
            }  # fmt: skip
        for breach in room.core.assessor.take_breaches() if room.core.assessor else ():
            deliver(room, Send(breach))  # SPEC §7.11: to everyone
        simulated = plan.ticks / room.config.physics_hz
        room.stats.record_cycle(now, physics.compute_s, simulated, physics.report)
        if physics.shared is not None:
            self.send(now)

    def on_failure(self, plan: Plan, physics: Physics, now: float) -> None:
        """The physics raised: it applied nothing, so its lazy requests wait again, and the
        failure counts towards freezing the room (rooms.failures)."""
        in_call, self.in_call = self.in_call, []
        deferred.put_back(self.room, in_call)
        engine_failed(self.room, physics.error)
