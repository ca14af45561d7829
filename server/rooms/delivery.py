"""What the room core's outputs do in the shell: an input applied to a room's core, and each
output it gives delivered to the room's clients (rooms.outputs; docs/decisions/room-core.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import wire

from .inputs import Input
from .outputs import Arrived, Departed, Removed, Send, SnapshotAll

if TYPE_CHECKING:
    from .room import Room


def apply_input(room: Room, entry: Input) -> None:
    """Apply ``entry`` to the room's core and deliver what it says."""
    core = room.core
    was_frozen = core.frozen
    core.apply(entry)
    if core.frozen and not was_frozen:
        room.stats.pause()
    for output in core.take_outputs():
        if isinstance(output, Send):
            if isinstance(output.message, wire.GrabEnded):  # its force is no one's now
                room.broadcast.forces.pop(output.message.user, None)
            deliver(room, output)
        elif isinstance(output, Arrived):
            room.roster.joined(output.user)
        elif isinstance(output, Departed):
            room.roster.left(output.departure)
        elif isinstance(output, SnapshotAll):
            room.broadcast.latest = room.share_state()
            for client in room.open_clients():  # SPEC §6.9: a snapshot to everyone
                room.broadcast.snapshot(client)
        elif isinstance(output, Removed):
            member = room.users.pop(output.user, None)
            if member is not None:
                if member.client is not None:
                    member.client.close("removed", output.reason)
                room.on_removed(member)


def deliver(room: Room, send: Send) -> None:
    """``send``'s message to its one user, or to every open client but ``send.exclude``."""
    message = send.message
    if isinstance(message, wire.Error):
        room.stats.errors[message.code] += 1
    if send.to is not None:
        member = room.users.get(send.to)
        if member is not None and member.client is not None:
            member.client.send_message(message)
        return
    tell_roster(room, room.clock())  # SPEC §7.5: the users it names are told first
    text = wire.encode_control(message)
    for client in room.open_clients(exclude=send.exclude):
        client.send_text(text)


def tell_roster(room: Room, now: float) -> None:
    """The roster's pending changes to every open client (SPEC §7.5)."""
    if room.roster.pending:
        room.roster.flush(room.open_clients(), now)
