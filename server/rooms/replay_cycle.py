"""A replay's cycle: the live cycle's steps (:mod:`rooms.cycle`) with a replayer's hooks.

A replay room's (:class:`rooms.replay_room.ReplayRoom`) playback says what each cycle plays
(:mod:`rooms.playback`): a seek, physics of no tick, or an advance of the ticks its speed makes
of the cycle; its :class:`rooms.replayer.Replayer` runs it in the physics step, in the room's
worker thread as a live room's physics, and the commit tells the watchers what it changed (the
recorded events after an advance, the difference from what they were told after a seek:
:mod:`rooms.told`). A failure pauses the playback and says why; nothing reaches the replayed
core but the recording (docs/decisions/replay-room.md).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

import wire
from tissue.simulation import StepReport

from .core import RoomCore
from .cycle import Advanced, Cycle, Physics
from .figures import send_stats
from .outputs import Arrived, Departed, Send
from .playback import ENDED
from .roster import roster_messages
from .schedule import Plan
from .told import Told, changes

if TYPE_CHECKING:
    from .replay_room import ReplayRoom

log = logging.getLogger("softroom.rooms")


@dataclass(frozen=True)
class ReplayPlan(Plan):
    """A cycle of a replay: ``seek`` a tick (then nothing else moves), or advance ``ticks``."""

    seek: int | None = None


def seek_of(plan: Plan) -> int | None:
    """The tick ``plan`` seeks (None: it advances, or it is a live room's)."""
    return plan.seek if isinstance(plan, ReplayPlan) else None


class ReplayCycle(Cycle):
    """A replay's cycle (rooms.cycle's steps): its playback says what each cycle plays, its
    replayer seeks or advances, and the watchers are told what that changed."""

    room: ReplayRoom

    def at_boundary(self, now: float) -> None:
        """Apply what came and expire the watchers' grace: a replay never catches up, its
        playback steps on the wall clock (rooms.playback)."""
        self.room._apply_inbox(now)
        self.room._expire(now)

    def next_plan(self, now: float) -> ReplayPlan:
        """The playback's step for this cycle, on the schedule's clocks of sends and stats."""
        room = self.room
        step = room.playback.step(now)
        plan = room.schedule.plan(now, frozen=True)  # its clocks of sends and stats
        send_now = plan.send_now and step.seek is None  # a seek's cycle sends snapshots after
        cycle_s = room.config.ticks_per_cycle / room.config.physics_hz
        soon = room.schedule.next_send <= now + 2 * cycle_s  # the next send is this state's
        share = step.seek is not None or (step.ticks > 0 and not send_now and soon)
        return ReplayPlan(plan.span, step.ticks, share, send_now, plan.stats_now, seek=step.seek)

    def before_physics(self, plan: Plan) -> None:
        room = self.room
        if room.playback_changed:
            room.playback_changed = False
            room.tell_all(room.replay_event())

    def works(self, plan: Plan) -> bool:
        return seek_of(plan) is not None or plan.ticks > 0

    def advance(self, plan: Plan) -> Advanced:
        """The replayer's seek or advance (a worker thread may run this), then the forces and,
        when ``plan.share``, the state quantised for the next send."""
        room = self.room
        seek = seek_of(plan)
        if seek is not None:
            room.replayer.seek(seek)
        else:
            room.replayer.advance(plan.ticks)
        core = room.replayer.core
        forces = forces_of(core)
        shared = None
        if plan.share:
            shared = room.broadcast.share(core.tick, core.time_s, core.sim.state.node_position)
        return StepReport(active_nodes=core.active_nodes), forces, shared  # for the stats

    def with_stats(self, now: float) -> None:
        room = self.room
        send_stats(room, now)
        if room.playback.playing:
            room.tell_all(room.replay_event())

    def on_failure(self, plan: Plan, physics: Physics, now: float) -> None:
        """The seek or advance raised: the playback pauses, and REST shows why."""
        room = self.room
        room.stats.engine_failures += 1
        room.failure = f"{type(physics.error).__name__}: {physics.error}"
        room.playback.pause(now)
        room.tell_all(room.replay_event())

    def commit(self, plan: Plan, physics: Physics, now: float) -> None:
        """The seek or advance is done at ``now``: tell the watchers what it changed."""
        room, seek = self.room, seek_of(plan)
        replayer = room.replayer
        room.core = replayer.core
        was_ended = room.playback.state == ENDED
        room.playback.reached(replayer.tick, now, seeked=seek is not None,
                              stuck=replayer.at_end)  # fmt: skip
        if physics.shared is not None:
            room.broadcast.latest = physics.shared
        room.broadcast.forces = {
            u: (float(f[0]), float(f[1]), float(f[2])) for u, f in (physics.forces or {}).items()
        }
        self._tell_what_changed(seek is not None)
        self._breaches(dropped=seek is not None)
        if plan.ticks:
            room.stats.record_cycle(now, physics.compute_s, plan.ticks / room.config.physics_hz,
                                    physics.report)  # fmt: skip
        status_changed = self._check_status()
        if seek is not None:
            for client in room.open_clients():
                room.broadcast.snapshot(client)
        if seek is not None or status_changed or (room.playback.state == ENDED) != was_ended:
            room.tell_all(room.replay_event())

    def _tell_what_changed(self, seeked: bool) -> None:
        """What the replayed core did: after an advance, its own events (those to one
        recorded user, its errors, are no watcher's; a reset's snapshot is the next delta);
        after a seek, the difference from what the watchers were told (rooms.told)."""
        room = self.room
        told = Told.of(room.core)
        if seeked:
            for message in changes(room.told, told, room.core.tick):
                room.tell_all(message)
        changed: list[wire.User | wire.Departure] = []  # told before what follows them
        for output in room.core.take_outputs():
            if isinstance(output, Arrived | Departed):
                changed.append(output.user if isinstance(output, Arrived) else output.departure)
            elif isinstance(output, Send) and output.to is None:
                self._tell_changes(changed)
                room.tell_all(output.message)
        self._tell_changes(changed)
        room.told = told

    def _tell_changes(self, changed: list[wire.User | wire.Departure]) -> None:
        for message in roster_messages(changed):  # SPEC §7.5
            self.room.tell_all(message)
        changed.clear()

    def _breaches(self, dropped: bool) -> None:
        """The assessor's breaches (rooms.assessment, attached to the replayer's core) as
        ``force_breach`` events; those of a seek's re-simulation came before the tick shown."""
        assessor = getattr(self.room.core, "assessor", None)
        if assessor is None:
            return
        breaches = assessor.take_breaches()
        if not dropped:
            for breach in breaches:
                self.room.tell_all(breach)

    def _check_status(self) -> bool:
        """Take the replayer's hash status; a first mismatch is logged (never hidden)."""
        room, replayer = self.room, self.room.replayer
        status = (
            replayer.checked_tick,
            replayer.mismatch_tick,
            replayer.truncated and not room.live,
        )
        changed = status != (room.checked_tick, room.mismatch_tick, room.truncated)
        if replayer.mismatch_tick is not None and room.mismatch_tick is None:
            log.warning("replay %s of session %s: the recorded state hash at tick %d does not "
                        "match the replay (another engine version?)", room.id, room.session_id,
                        replayer.mismatch_tick)  # fmt: skip
        room.checked_tick, room.mismatch_tick, room.truncated = status
        return changed and (room.mismatch_tick is not None or room.truncated)


def forces_of(core: RoomCore) -> dict[int, np.ndarray]:
    """Each grab's reaction force on ``core`` (what the watchers' ``forces`` carry)."""
    return {user: core.sim.reaction_force(c) for user, c in core.contacts()}
