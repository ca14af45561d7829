"""A room: one tissue that every user in it acts on together (docs/design.md §2, issue 5).

The shell around a :class:`rooms.core.RoomCore`: lifecycle hooks as Colyseus has them
(:meth:`Room.join`, :meth:`Room.leave`, :meth:`Room.dispose`; a runner in :mod:`web` starts and
stops the loop), the connections of its users and requests queued to the next cycle boundary.
Its cycle is :mod:`rooms.cycle` (:meth:`Room.plan_cycle`, :meth:`Room.physics`,
:meth:`Room.finish_cycle`), on the injected clock: the web runner runs the physics in a worker
thread, a test runs it in line with a fake clock.

Requests are stamped with the tick of the boundary that applies them, in arrival order, and
applied to the core, so its log is what was applied at which tick (:mod:`rooms.inputs`); each is
handled on its own, so a bad one is answered with its error and the loop goes on. Decisions made
on wall time (a dropped user's grace ran out, a lease went idle) enter the log as inputs too.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

import tissue
import wire
from tissue.simulation import Simulation

from . import deferred
from .admission import Admission
from .assessment import Assessor
from .broadcast import Broadcast
from .clients import Client
from .config import RoomConfig
from .core import RoomCore
from .cycle import Cycle, Physics
from .delivery import apply_input, tell_roster
from .delta import Shared
from .errors import JoinError
from .failures import EngineFailures
from .figures import ClientFigures, describe_room, room_figures, send_stats
from .handlers import REPLAY_REQUESTS, ROLE_REQUESTS
from .inputs import Input, Joined, LeaseExpired, Left, Requested, on_micrometre_grid
from .material_changes import MaterialChanges
from .members import Member, Welcomes, expel_now, expire_graces, leave_now, send_welcome, take_back
from .outputs import clip
from .rates import RateLedger
from .refusals import over_rate
from .roster import Roster
from .schedule import Plan, Schedule
from .sources import RoomSource
from .stats import RoomStats

Clock = Callable[[], float]


def _nothing() -> None:
    pass


def _ignore(_member: Member) -> None:
    pass


class Room:
    """One tissue, its users and its cycle; ``clock`` s, monotonic. See the module docstring."""

    #: The loop may sleep past cycle boundaries until its next send or input
    #: (RoomConfig.ticks_per_wake, :meth:`wait_after`; docs/decisions/room-wakes.md).
    wakes_on_input = True
    #: Its cycle's kind: a live room's advances its core (a replay's, its replayer).
    cycle_kind: ClassVar[type[Cycle]] = Cycle

    def __init__(
        self,
        room_id: str,
        source: RoomSource,
        config: RoomConfig | None = None,
        material: tissue.Material | None = None,
        *,
        clock: Clock,
        log: list[Input] | None = None,
        core: RoomCore | None = None,
    ) -> None:
        self.id = room_id
        self.source = source
        self.clock = clock
        #: ``core``: a core restored from a checkpoint (rooms.checkpoint), else a new one.
        self.core = core if core is not None else RoomCore(source, config, material, log=log)
        if self.core.assessor is None:  # a session starts here (docs/decisions/assessment.md)
            self.core.assessor = Assessor(self.core)
        self.config = self.core.config
        self.node_count = self.core.node_count
        self.triangle_count = len(self.core.triangles)
        rest = source.model.node_rest_position
        self.rest32 = rest.astype(np.float32)
        self.welcomes = Welcomes()
        self.roster = Roster(self.config.roster_interval_s, self.clock())
        self.broadcast = Broadcast(
            self.config, rest, self.sim.state.node_position, self.core.tick, self.core.time_s
        )
        self.users: dict[int, Member] = {}
        self.rates = RateLedger(self.config)
        self.inbox: deque[tuple[int, Client | None, Any]] = deque()
        #: A large body's material changes, held while their model is made on a thread.
        self.materials = MaterialChanges(
            self.config.material_thread_min_nodes, lambda: self.sim.model, self._queue
        )
        now = clock()
        self.stats = RoomStats(self.config.physics_hz, now)
        self.failures = EngineFailures(self.config.max_engine_failures)
        wake_ticks = self.config.ticks_per_wake if self.wakes_on_input else 0
        self.schedule = Schedule(self.config, now, wake_ticks)
        #: What happens between two boundaries (rooms.cycle): :meth:`plan_cycle` and the
        #: others below run its steps.
        self.cycle = self.cycle_kind(self)
        self.client_figures = ClientFigures(now)
        #: Bytes written to the connections that have gone (:attr:`bytes_out_total`).
        self.departed_bytes = 0
        self.closed = False
        #: Whether what lasts of the room is not being saved (web.keeper sets it: a full disk,
        #: or a database away past its outage bound); its figures say so.
        self.not_saved = False
        #: The principal who owns the room (web.keeper records it, web.access decides who
        #: manages it; None for a room of a test).
        self.owner_id: str | None = None
        #: Called when a join, a request or a leave comes (the runner wakes an idle room).
        self.on_input: Callable[[], None] = _nothing
        #: Called with a member an instructor removed (the web layer revokes its invitation).
        self.on_removed: Callable[[Member], None] = _ignore

    @property
    def sim(self) -> Simulation:
        return self.core.sim

    @property
    def tick(self) -> int:
        return self.core.tick

    @property
    def frozen(self) -> bool:
        return self.core.frozen

    @property
    def latest(self) -> Shared:
        return self.broadcast.latest

    @property
    def time_s(self) -> float:
        return self.latest.time_s

    # --- lifecycle ------------------------------------------------------------------------------

    def dispose(self, close: str = "room_closed", reason: str = "room closed") -> None:
        """on_dispose: close every client; the runner stops the loop."""
        if self.closed:
            return
        self.closed = True
        for member in self.users.values():
            if member.client is not None:
                member.client.close(close, reason)
        self.on_input()

    def join(self, join: wire.Join, admission: Admission) -> Client:
        """on_join: a checked join message of the person ``admission`` admits (its credentials
        were checked by whoever made it: web.access); the new client, with its welcome and
        snapshot queued. A person who is a member already takes that member back.

        Raises JoinError (unsupported_version, room_full, unauthorised for a closed room).
        """
        member = take_back(self, join, admission)
        if member is None:
            if len(self.users) >= self.config.max_users:
                raise JoinError("room_full", f"the room has {len(self.users)} users", "room_full")
            member = Member(self.core.next_user, admission.name, admission.role, None,
                            person=admission.person)  # fmt: skip
            self.users[member.user] = member
            # Applied at once, at the tick of the boundary before it: a join moves nothing.
            apply_input(self, Joined(self.core.tick, member.user, member.name, member.role))
        member.dropped_at = None
        member.grace_s = None
        # The person's buckets, as its last connection left them (rooms.rates).
        rates = self.rates.rates_for(member, self.users.values(), self.clock())
        client = Client(member.user, member.name, member.role, self.config, self.node_count,
                        self.broadcast.threshold, clock=self.clock, rates=rates)  # fmt: skip
        member.client = client
        send_welcome(self, client, join, member)
        self.broadcast.quiet_sends = 0  # a newcomer gets a few deltas after its snapshot
        self.on_input()
        return client

    def leave(self, client: Client, reason: str = "left") -> None:
        """on_leave: ``reason`` "left" (a clean close) or "dropped" (resumable for a while).

        Applied at the next cycle boundary (the engine may be running), after a material
        change of its still held (rooms.material_changes)."""
        if not self.materials.holds(client, ("leave", reason)):
            self._queue(client, ("leave", reason))

    def expel(self, person: str, reason: str) -> bool:
        """Take ``person`` out of the room (its invitation was revoked): its connection closed
        with 4004 ``removed`` and the others told, at the next cycle boundary. False if the
        person is not a member."""
        member = next((m for m in self.users.values() if m.person == person), None)
        if member is None:
            return False
        self.inbox.append((member.user, member.client, ("expel", reason)))
        self.on_input()
        return True

    # --- requests -------------------------------------------------------------------------------

    def refused_for_rate(self, client: Client, kind: str, seq: int | None) -> bool:
        """Whether a request of type ``kind`` from ``client`` is refused for rate (answered, or
        the client closed): the check of :meth:`submit`, made before the request is decoded
        (web.frame_head); if it passes, the request's tokens are taken."""
        return client.closed is not None or over_rate(
            client, kind, seq, self.clock(), self.stats.errors
        )

    def submit(self, client: Client, message: wire.Message, checked: bool = False) -> None:
        """A decoded request from ``client``: answered at once (ack, refusals, a ping to an
        idle room) or queued (a ping too, answered at its boundary:
        docs/decisions/pong-at-the-boundary.md); ``checked``: its rate was checked already
        (:meth:`refused_for_rate`)."""
        if client.closed:
            return
        kind = message.type
        seq = getattr(message, "seq", None)
        if not checked and over_rate(client, kind, seq, self.clock(), self.stats.errors):
            return  # SPEC §6.14
        if isinstance(message, wire.Ping):  # answered where what came before it is applied
            if self.idle:  # nothing waits to be applied: this tick is its boundary, no wake
                self.pong(client, message)
            else:
                deferred.queue(self, client, message)
        elif isinstance(message, wire.Ack):
            client.send_state.ack(message.frame)
        elif kind == "join":
            self._error(client, seq, "already_joined", "this connection has joined")
        elif kind in REPLAY_REQUESTS:
            self._error(client, seq, "read_only", f"{kind} is for replay rooms; this room is live")
        elif kind not in ROLE_REQUESTS.get(client.role, ()):
            self._error(client, seq, "forbidden", f"a {client.role} may not send {kind}")
        elif kind in deferred.LAZY_REQUESTS:
            deferred.queue(self, client, message)
        elif not self.materials.holds(client, message):
            self._queue(client, message)

    def _queue(self, client: Client, message: wire.Message | tuple) -> None:
        self.inbox.append((client.user, client, message))
        self.on_input()

    def _error(self, client: Client, seq: int | None, code: str, message: str) -> None:
        self.stats.errors[code] += 1
        client.send_message(wire.Error(seq=seq, code=code, message=clip(message)))

    def _apply_inbox(self, now: float, count: int | None = None) -> None:
        """The inbox's first ``count`` entries (all when None), in order."""
        for _ in range(len(self.inbox) if count is None else count):
            user_id, client, message = self.inbox.popleft()
            if isinstance(message, deferred.Stamped):  # due now (rooms.deferred)
                message = message.message
            member = self.users.get(user_id)
            if member is not None and isinstance(message, tuple) and message[0] == "expel":
                expel_now(self, member, message[1])  # whichever connection it has now
            elif member is None or member.client is not client:
                continue  # already removed, or resumed by a newer connection
            elif isinstance(message, tuple):
                leave_now(self, member, message[1], now)
            elif client is None or client.closed:
                continue  # it left before it came up
            elif isinstance(message, wire.Ping):
                self.pong(client, message)
            else:
                apply_input(self, Requested(self.core.tick, user_id, on_micrometre_grid(message)))

    def pong(self, client: Client, ping: wire.Ping, time_s: float | None = None) -> None:
        """Answer ``ping`` at the boundary that applies the requests before it, with that
        boundary's simulation time (``time_s``, else the core's): every state frame with a
        later ``time_s`` reflects them (the load tool's drag latency, loadtest; SPEC §7.4)."""
        server_time_s = self.core.time_s if time_s is None else time_s
        client.send_message(
            wire.Pong(seq=ping.seq, time_s=ping.time_s, server_time_s=server_time_s)
        )

    def departed(self, user_id: int, reason: str) -> None:
        """Log that ``user_id`` dropped or left (rooms.members: ``reason`` as Left's)."""
        apply_input(self, Left(self.core.tick, user_id, reason))

    def settle_restored_members(self) -> None:
        """After a restore (web.keeper): a user the core holds but the shell has no member for
        (a checkpoint written before its members) leaves as one whose grace ended; a member
        with no connection is dropped, so its grab ends (SPEC §6.1: a dropped identity's grab
        ends when it drops) until it comes back and grabs again."""
        for user_id in [u for u in self.core.users if u not in self.users]:
            apply_input(self, Left(self.core.tick, user_id, "timeout"))
        for member in self.users.values():
            if member.client is None:
                apply_input(self, Left(self.core.tick, member.user, "dropped"))

    def tend(self, now: float) -> None:
        """An idle room's wall-time deadlines at ``now`` (:attr:`idle`), without a cycle: the
        dropped users' grace, and the watchers' stats."""
        self._expire(now)
        tell_roster(self, now)  # an idle room has no send to wait for
        if self.schedule.stats_due(now):
            send_stats(self, now)

    def _expire(self, now: float) -> None:
        for user_id in self.core.expired_leases():
            apply_input(self, LeaseExpired(self.core.tick, user_id))
        expire_graces(self, now)

    def _holds_grab(self, user_id: int) -> bool:
        user = self.core.users.get(user_id)
        return user is not None and user.grab is not None

    def open_clients(self, exclude: int | None = None) -> list[Client]:
        return [
            m.client
            for m in self.users.values()
            if m.client is not None and not m.client.closed and m.user != exclude
        ]

    def share_state(self) -> Shared:
        core = self.core
        return self.broadcast.share(core.tick, core.time_s, self.sim.state.node_position)

    # --- the cycle (rooms.cycle: the names web.room_loop calls) -------------------------------

    def plan_cycle(self, now: float) -> Plan:
        """A cycle boundary at ``now``: apply what came, then say what this cycle does."""
        return self.cycle.plan(now)

    def physics(self, plan: Plan) -> Physics:
        """The cycle's physics; a worker thread may run it."""
        return self.cycle.physics(plan)

    def send_due(self, plan: Plan, now: float) -> None:
        """The sends due at the cycle's start (the physics may be running meanwhile)."""
        self.cycle.send_due(plan, now)

    def finish_cycle(self, plan: Plan, physics: Physics, now: float) -> float:
        """Commit the physics done at ``now``; the seconds to wait before the next cycle."""
        return self.cycle.finish(plan, physics, now)

    def wait_after(self, delay: float) -> tuple[float, bool]:
        """(seconds, whether an input ends the wait) the loop waits after a cycle."""
        return self.cycle.wait_after(delay)

    def run_cycle(self) -> float:
        """One whole cycle in line (tests, tools): plan, physics, sends; the wait after it."""
        return self.cycle.run()

    @property
    def idle(self) -> bool:
        """Nothing to step, send or apply: the tissue at rest (or the room frozen), no request
        waiting, and every client holding the state as it is. The runner then waits for the next
        input (:attr:`on_input`) or ``idle_poll_s``, for the deadlines on wall time."""
        core = self.core
        quiet = self.broadcast.quiet and not self.roster.pending  # sends flush the roster
        return (core.at_rest or core.frozen) and not self.inbox and quiet

    def member_clients(self) -> list[Client]:
        return [m.client for m in self.users.values() if m.client is not None]

    def grab_node(self, user_id: int) -> int | None:
        user = self.core.users.get(user_id)
        return None if user is None or user.grab is None else user.grab.node

    # --- figures --------------------------------------------------------------------------------

    @property
    def bytes_out_total(self) -> int:
        """Bytes written to every client since the room started."""
        return self.departed_bytes + sum(c.bytes_sent for c in self.member_clients())

    def figures(self) -> dict:
        """The room's statistics for REST and metrics."""
        return room_figures(self)

    def describe(self) -> dict:
        """The room as REST shows it (no secrets)."""
        return describe_room(self)
