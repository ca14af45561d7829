"""What a replay's watchers were told of the replayed core, and the messages that bring them up
to date with the core as it is now (docs/decisions/replay-room.md).

A replay room cannot forward the core's own outputs: a seek lands at any tick, and a log
replayed up to it says nothing on the way. So after every cycle and every seek it compares
what its watchers were told (:class:`Told`) with the core and sends the difference, in the
order a live room would have sent it: grabs and locks that ended, the users who left and
came (``roster``), the settings, then the locks and grabs in force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import wire

from .core import RoomCore
from .outputs import lock_messages
from .roster import roster_messages


@dataclass(frozen=True)
class Told:
    """The users (name, role), grabs (seq, node), locks (nodes) and settings of a core."""

    users: dict[int, tuple[str, str]]
    grabs: dict[int, tuple[int, int]]
    locks: dict[int, tuple[int, ...]]
    settings: wire.Settings

    @classmethod
    def of(cls, core: RoomCore) -> Told:
        """``core`` as it is (read it while its physics is not running)."""
        users = list(core.users.values())
        return cls(
            users={u.user: (u.name, u.role) for u in users},
            grabs={u.user: (u.grab.seq, u.grab.node) for u in users if u.grab is not None},
            locks={
                lease.user: tuple(int(n) for n in lease.nodes)
                for lease in core.leases.leases.values()
            },
            settings=core.settings(),
        )

    def wire_users(self) -> list[wire.User]:
        """The users as a welcome lists them (SPEC §7.1)."""
        return [wire.User(user=u, name=n, role=r) for u, (n, r) in self.users.items()]

    def in_force(self, tick: int) -> list[wire.Message]:
        """The locks and grabs in force, as a newcomer gets them after its snapshot."""
        messages: list[wire.Message] = []
        for user, nodes in self.locks.items():
            messages.extend(lock_messages(user, True, _array(nodes)))
        for user, (seq, node) in self.grabs.items():
            messages.append(wire.GrabGranted(user=user, seq=seq, node=node, tick=tick))
        return messages


def changes(before: Told, after: Told, tick: int) -> list[wire.Message]:
    """The messages that take a watcher who was told ``before`` to ``after``, at ``tick``."""
    messages: list[wire.Message] = []
    for user in before.grabs:
        if user not in after.grabs:
            messages.append(wire.GrabEnded(user=user, reason="released", tick=tick))
    for user, nodes in before.locks.items():
        if after.locks.get(user) != nodes:
            messages.extend(lock_messages(user, False, _array(nodes)))
    left = [wire.Departure(user=user, reason="left") for user in before.users
            if user not in after.users]  # fmt: skip
    joined = [wire.User(user=user, name=name, role=role)
              for user, (name, role) in after.users.items()
              if before.users.get(user) != (name, role)]  # fmt: skip
    messages.extend(roster_messages([*joined, *left]))  # SPEC §7.5: distinct users
    change = settings_change(before.settings, after.settings)
    if change is not None:
        messages.append(
            wire.RoomChanged(user=0, seq=0, change=change, tick=tick, settings=after.settings)
        )
    for user, nodes in after.locks.items():
        if before.locks.get(user) != nodes:
            messages.extend(lock_messages(user, True, _array(nodes)))
    for user, held in after.grabs.items():
        if before.grabs.get(user) != held:
            seq, node = held
            messages.append(wire.GrabGranted(user=user, seq=seq, node=node, tick=tick))
    return messages


def settings_change(before: wire.Settings, after: wire.Settings) -> str | None:
    """The ``room_change`` (SPEC §7.8) that names how ``after`` differs from ``before``; None if
    it does not (the first difference found, when several changed at once)."""
    if before == after:
        return None
    if before.frozen != after.frozen:
        return "freeze" if after.frozen else "resume"
    if before.material != after.material:
        return "material"
    if (before.depth_policy, before.depth) != (after.depth_policy, after.depth):
        return "depth"
    return "assessment"  # protocol 4: the force limits or the task (the only other settings)


def _array(nodes: tuple[int, ...]) -> np.ndarray:
    return np.asarray(nodes, dtype=np.int64)
