"""A replay room: a recorded session streamed to its watchers over the live protocol (issue 19
item 2; docs/decisions/replay-room.md).

The live room's shell (:class:`rooms.room.Room`: connections, welcome, snapshots, deltas, the
watchers' views, figures) with its physics replaced by a :class:`rooms.replayer.Replayer`
driven by a pure playback clock (:mod:`rooms.playback`): the live cycle's steps
(:mod:`rooms.cycle`) with a replay's hooks (:mod:`rooms.replay_cycle`).
Its watchers are not users of the replayed core: nothing they send reaches it, so its state
and hashes stay the recording's. The replay controls (SPEC §6: ``replay_play``,
``replay_pause``, ``replay_seek``, ``replay_speed``) are taken at the next cycle boundary; every
live request is answered ``read_only``. No clock of its own, no thread: the web runner runs
its cycles as a live room's, the physics (a seek or an advance) in the room's worker thread.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import wire

from . import deferred
from .admission import Admission
from .clients import Client
from .cycle import Cycle
from .errors import JoinError
from .handlers import INSTRUCTOR_REQUESTS, REPLAY_REQUESTS
from .members import Member, expel_now, expire_graces, leave_now, take_back
from .organ_label import organ_label
from .playback import Playback
from .refusals import over_rate
from .replay_cycle import ReplayCycle
from .replayer import Replayer
from .room import Room
from .told import Told

#: The first user id of a replay's watchers: a recording's users count from 1 (RoomCore
#: next_user), so these never name one of them.
WATCHER_IDS = 2**31

#: What a live room's users send: refused in a replay (SPEC §6.16 ``read_only``).
LIVE_REQUESTS = INSTRUCTOR_REQUESTS
#: The roles that control a replay's playback (an observer only watches it).
CONTROLLERS = frozenset({"instructor"})


def _ignore(_room: ReplayRoom) -> None:
    pass


class ReplayRoom(Room):
    """The replay of ``replayer`` as a room ``room_id``; see the module docstring.

    ``live``: the session is still being recorded (its recording is not cut off, only not
    finished); ``linger_s``: how long it stays open with no watcher (then
    :attr:`on_abandoned` is called once; the web layer closes it); ``max_lag_s``: how far
    behind the replayer may fall before playing drops the debt (rooms.playback).
    """

    cycle_kind: ClassVar[type[Cycle]] = ReplayCycle

    def __init__(
        self,
        room_id: str,
        replayer: Replayer,
        *,
        clock: Callable[[], float],
        session_id: str = "",
        live: bool = False,
        linger_s: float = 60.0,
        max_lag_s: float = 0.25,
    ) -> None:
        core = replayer.core
        super().__init__(room_id, core.source, core.config, clock=clock, core=core)
        self.replayer = replayer
        self.session_id = session_id
        self.linger_s = linger_s
        now = clock()
        self.playback = Playback(
            replayer.start_tick, replayer.end_tick, physics_hz=self.config.physics_hz,
            cycle_ticks=self.config.ticks_per_cycle, now=now, max_lag_s=max_lag_s,
        )  # fmt: skip
        self.playback.reached(replayer.tick, now)
        #: What the watchers were told of the replayed core (rooms.told).
        self.told = Told.of(core)
        self.checked_tick, self.mismatch_tick = replayer.checked_tick, replayer.mismatch_tick
        #: A session still recording (``live``) is not cut off: it plays to its last chunk.
        self.live = live
        self.truncated = replayer.truncated and not live
        #: Why the last seek or advance failed (None: it did not); REST shows it.
        self.failure: str | None = None
        self.next_watcher = WATCHER_IDS
        self.empty_since: float | None = now
        #: Called once when the room had no watcher for ``linger_s`` (web.replays closes it).
        self.on_abandoned: Callable[[ReplayRoom], None] = _ignore
        #: No one watched it for ``linger_s``: it is closing (a new replay takes its place).
        self.abandoned = False
        #: A control changed the playback: everyone is told at the boundary (ReplayCycle).
        self.playback_changed = False

    # --- watchers --------------------------------------------------------------------------------

    def join(self, join: wire.Join, admission: Admission) -> Client:
        """A watcher joins: the welcome lists the recording's users at the tick shown (the
        watcher is none of them), then a snapshot, the grabs and locks in force and a
        ``replay`` event. JoinError as a live room's."""
        member = take_back(self, join, admission)
        if member is None:
            if len(self.users) >= self.config.max_users:
                raise JoinError("room_full", f"the replay has {len(self.users)} watchers",
                                "room_full")  # fmt: skip
            member = Member(self.next_watcher, admission.name, admission.role, None,
                            person=admission.person)  # fmt: skip
            self.next_watcher += 1
            self.users[member.user] = member
        member.dropped_at = None
        client = Client(member.user, member.name, member.role, self.config, self.node_count,
                        self.broadcast.threshold, clock=self.clock)  # fmt: skip
        member.client = client
        self._welcome(client, join, member)
        self.broadcast.quiet_sends = 0
        self.empty_since = None
        self.on_input()
        return client

    def _welcome(self, client: Client, join: wire.Join, member: Member) -> None:
        # From what the watchers were told, not the core: its physics may be running.
        welcome = wire.Welcome(
            seq=join.seq, client_id=member.user, room=self.id, role=member.role,
            protocol=join.protocol, tick=self.latest.tick, settings=self.told.settings,
            users=self.told.wire_users(), resume_token=member.resume_token,
            organ=organ_label(self.source),
        )  # fmt: skip
        client.send_frame(wire.encode_welcome(welcome, self.rest32, self.core.triangles),
                          state=False)  # fmt: skip
        self.broadcast.snapshot(client)
        for message in self.told.in_force(self.latest.tick):
            client.send_message(message)
        client.send_message(self.replay_event())

    def departed(self, user_id: int, reason: str) -> None:
        """Nothing logged: a replay's log is the recording's."""

    def _expire(self, now: float) -> None:
        """The watchers' grace (a replay has no leases of its own: the recording's expire as
        recorded), and the linger of a replay no one watches."""
        expire_graces(self, now)
        if any(m.client is not None for m in self.users.values()):
            self.empty_since = None
        elif self.empty_since is None:
            self.empty_since = now
        elif now - self.empty_since >= self.linger_s and not self.abandoned:
            self.abandoned = True
            self.on_abandoned(self)

    # --- requests --------------------------------------------------------------------------------

    def submit(self, client: Client, message: wire.Message, checked: bool = False) -> None:
        """A replay control is queued to the next boundary, a live request refused
        ``read_only``; ping, ack and join as in a live room (``checked``: as Room.submit)."""
        kind = message.type
        if kind not in REPLAY_REQUESTS and kind not in LIVE_REQUESTS:
            super().submit(client, message, checked)
            return
        seq = getattr(message, "seq", None)
        if client.closed or (
            not checked and over_rate(client, kind, seq, self.clock(), self.stats.errors)
        ):
            return  # SPEC §6.14, as a live room's
        if kind in LIVE_REQUESTS:
            self._error(client, seq, "read_only", f"this is a replay: {kind} changes nothing")
        elif client.role not in CONTROLLERS:
            self._error(client, seq, "forbidden", f"a {client.role} may not send {kind}")
        else:
            self.inbox.append((client.user, client, message))
            self.on_input()

    def _apply_inbox(self, now: float, count: int | None = None) -> None:
        for _ in range(len(self.inbox) if count is None else count):
            user_id, client, message = self.inbox.popleft()
            if isinstance(message, deferred.Stamped):  # a ping (rooms.deferred): no call here
                message = message.message
            member = self.users.get(user_id)
            if member is not None and isinstance(message, tuple) and message[0] == "expel":
                expel_now(self, member, message[1])
            elif member is None or member.client is not client:
                continue
            elif isinstance(message, tuple):
                leave_now(self, member, message[1], now)
            elif client is not None and not client.closed:
                if isinstance(message, wire.Ping):
                    self.pong(client, message)
                else:
                    self._control(client, message, now)

    def _control(self, client: Client, message: wire.Message, now: float) -> None:
        playback = self.playback
        try:
            if isinstance(message, wire.ReplayPlay):
                playback.play(now)
            elif isinstance(message, wire.ReplayPause):
                playback.pause(now)
            elif isinstance(message, wire.ReplaySeek):
                playback.seek(message.tick, now)
                return  # announced when the seek is done
            elif isinstance(message, wire.ReplaySpeed):
                playback.set_speed(message.speed, now)
        except ValueError as error:
            self._error(client, getattr(message, "seq", None), "bad_value", str(error))
            return
        self.playback_changed = True

    @property
    def idle(self) -> bool:
        """Paused (or ended), no seek waiting, no request waiting, every watcher up to date."""
        playback = self.playback
        waiting = playback.playing or playback.pending_seek is not None
        return not waiting and not self.inbox and self.broadcast.quiet

    # --- what it says ----------------------------------------------------------------------------

    def replay_event(self) -> wire.Message:
        """The ``replay`` event (SPEC §7): where the playback is and what the hashes say."""
        playback = self.playback
        return wire.Replay(
            tick=playback.tick, start_tick=playback.start_tick, end_tick=playback.end_tick,
            playing=playback.playing, speed=playback.speed, checked_tick=self.checked_tick,
            mismatch_tick=self.mismatch_tick, truncated=self.truncated,
        )  # fmt: skip

    def tell_all(self, message: wire.Message) -> None:
        text = wire.encode_control(message)
        for client in self.open_clients():
            client.send_text(text)

    def describe(self) -> dict:
        """The room as REST shows it, with its replay's state."""
        playback = self.playback
        return {
            **super().describe(),
            "replay": {
                "session": self.session_id, "state": playback.state, "tick": playback.tick,
                "start_tick": playback.start_tick, "end_tick": playback.end_tick,
                "speed": playback.speed, "checked_tick": self.checked_tick,
                "mismatch_tick": self.mismatch_tick, "truncated": self.truncated,
                "dropped_ticks": playback.dropped_ticks, "failure": self.failure,
            },
        }  # fmt: skip
