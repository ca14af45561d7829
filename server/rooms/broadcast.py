"""What a room sends on its send clock: state frames, reaction forces and figures.

At send_hz each trainee gets a delta against what it holds (:mod:`rooms.delta`), each role of
watchers the frames of its view (:mod:`rooms.watch`), each grabbing trainee its reaction force
and the watchers everyone's in one ``forces`` (SPEC §7.9). A client whose last state frame is
still waiting for its socket is skipped (the next delta coalesces); one that waited past
``stale_frame_s`` gets a fresh snapshot in its place, and one whose frame, that snapshot
included, waited past ``too_slow_s`` is closed (SPEC §1.6, §9.2; rooms.clients).
"""

from __future__ import annotations

import numpy as np

import wire
from wire import CLOSE_CODES

from .clients import Client
from .config import RoomConfig
from .delta import Quantiser, Shared
from .stats import RoomStats
from .watch import WatchView

Force = tuple[float, float, float]


class Broadcast:
    """The shared state of the last send and each watching role's view."""

    def __init__(
        self,
        config: RoomConfig,
        rest: np.ndarray,
        position: np.ndarray,
        tick: int = 0,
        time_s: float = 0.0,
    ) -> None:
        self.config = config
        self.quantiser = Quantiser(rest, config.box_margin_m, config.quantised)
        threshold = config.delta_threshold_m
        self.threshold = self.quantiser.half_step_m if threshold is None else float(threshold)
        self.latest: Shared = self.quantiser.shared(tick, time_s, position)
        # What each watching role holds (rooms.watch): instructors every change the trainees
        # get, observers what they can see.
        observer_threshold = max(self.threshold, config.observer_threshold_m)
        self.views = {
            "instructor": WatchView(self.quantiser, self.threshold, self.latest),
            "observer": WatchView(self.quantiser, observer_threshold, self.latest),
        }
        self.last_sent: Shared = self.latest  # the state of the last send (tests compare it)
        self.send_count = 0
        #: Sends in a row that changed nothing and reached every client (see :attr:`quiet`).
        self.quiet_sends = 0
        self._previous_serial = 0
        #: The last snapshot made for a trainee, and of which state (_snapshot_frame).
        self._snapshot_made: tuple[Shared | None, bytes] = (None, b"")
        self.forces: dict[int, Force] = {}

    def share(self, tick: int, time_s: float, position: np.ndarray) -> Shared:
        """Quantise ``position`` for the sends (only before a send: quantising every node every
        cycle cost more than a cycle's physics on large bodies, docs/decisions/room-core.md)."""
        return self.quantiser.shared(tick, time_s, position)

    def snapshot(self, client: Client) -> None:
        """A snapshot of the latest state: a watcher's of its role's view, brought up to it."""
        client.send_frame(self._snapshot_frame(client))

    def _snapshot_frame(self, client: Client) -> bytes:
        view = self.views.get(client.role)
        if view is None:
            # A class joining at once: one snapshot of the latest state, numbered for each.
            shared, made = self._snapshot_made
            if shared is not self.latest:
                made = client.send_state.snapshot(self.latest)
                self._snapshot_made = (self.latest, made)
                return made
            return client.send_state.snapshot(shared, encoded=made)
        view.advance(self.latest)
        return view.snapshot(client)

    def send_states(self, clients: list[Client], now: float, stats: RoomStats) -> None:
        """Each client its frame of ``latest`` (the engine may be running: this reads only the
        shared copy and the quantiser, which the physics leaves alone this cycle)."""
        self.send_count += 1
        shared = self.last_sent = self.latest
        by_view: dict[str, list[Client]] = {role: [] for role in self.views}
        reached_all = True
        for client in clients:
            if client.too_slow(now):
                waited = self.config.too_slow_s
                client.close("too_slow", f"too slow: no frame written for {waited:g} s")
                stats.closes[CLOSE_CODES["too_slow"]] += 1
                continue
            if client.stale(now):
                client.refresh(self._snapshot_frame(client))
                stats.refreshes += 1
                reached_all = False
                continue
            if client.state_pending:
                client.frames_skipped += 1  # coalesced into the next delta
                reached_all = False
                continue
            if client.role in by_view:
                by_view[client.role].append(client)
                continue
            changed = self.quantiser.changed_since(client.send_state.last_serial)
            client.send_frame(client.send_state.delta(shared, changed))
        # The send that may be the last before the room idles reaches every watcher, so each
        # holds the room's last tick as a trainee does (docs/decisions/watchers-in-step.md).
        skip_in_step = self.quiet_sends == 0
        for role, members in by_view.items():
            if members:
                self.views[role].advance(shared)
                self.views[role].send(members, skip_in_step)
        self._send_forces(clients, shared.tick)
        changed = self.quantiser.changed_since(shared.serial - 1)
        still = shared.serial == self._previous_serial or (changed is not None and not changed.size)
        self._previous_serial = shared.serial
        self.quiet_sends = self.quiet_sends + 1 if still and reached_all and not self.forces else 0

    @property
    def quiet(self) -> bool:
        """Whether every client holds the state as it is: two sends in a row changed nothing
        and reached everyone (a watcher's view takes the last small differences of a node once
        it has stopped, rooms.watch, so one quiet send is not enough)."""
        return self.quiet_sends >= 2

    def _send_forces(self, clients: list[Client], tick: int) -> None:
        if not self.forces:
            return
        for client in clients:  # SPEC §7.9: a trainee gets its own force
            force = self.forces.get(client.user)
            if force is not None and client.role == "trainee" and not client.closed:
                client.send_text(
                    wire.encode_control(wire.Force(user=client.user, tick=tick, force_n=force)),
                    key="force",
                )
        watchers = [c for c in clients if c.role != "trainee" and not c.closed]
        if watchers:
            text = wire.encode_control(wire.Forces(tick=tick, forces=[
                wire.UserForce(user=user, force_n=force) for user, force in self.forces.items()
            ]))  # fmt: skip
            for client in watchers:
                client.send_text(text, key="forces")
