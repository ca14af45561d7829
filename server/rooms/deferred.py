"""Drags and pings that wait for the room's next physics call instead of waking its loop.

A loop woken only for its sends and inputs (docs/decisions/room-wakes.md) caught its physics up
to every drag's boundary in a call of its own, ~55 a second for a room of 5 dragging. A drag
whose whole effect is moving a held drag's tool, and a ping, now wait in the inbox stamped with
the tick a loop woken every cycle applies them at (:meth:`rooms.schedule.Schedule.input_ticks`),
and the next call that crosses that tick applies them there, between its ticks
(:meth:`rooms.core.RoomCore.step_physics`); when it is committed they are logged at their ticks
and a ping is answered with its tick's time, before the send of that call's share: the frame a
drag first shows in is the one it showed in before (docs/decisions/drags-in-the-call.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import wire

from .clients import Client
from .core import Move
from .inputs import Requested, on_micrometre_grid

if TYPE_CHECKING:
    from .room import Room

#: Requests that wait for the next physics call (a drag only when it just moves a tool).
LAZY_REQUESTS = frozenset({"drag", "ping"})


@dataclass(frozen=True)
class Stamped:
    """A lazy request in the inbox, with the tick it is due at."""

    tick: int
    message: wire.Message


class InCall(NamedTuple):
    """A lazy request the next physics call applies at ``tick``: a drag's ``move``, or a
    ping (``move`` None) answered when the call is committed."""

    tick: int
    client: Client
    message: wire.Message
    move: Move | None


def queue(room: Room, client: Client, message: wire.Message) -> None:
    """A drag or a ping from ``client`` into ``room``'s inbox, stamped with the tick a loop
    woken every cycle applies it at; it wakes only a room that waits for input (idle) or a
    frozen one (its physics does not move to the tick). An idle room's clock has paused at its
    tick, which its wake applies it at (Schedule.restart): the schedule's boundaries since the
    room went idle are not counted (docs/decisions/pong-at-the-boundary.md)."""
    core = room.core
    wake = room.idle or core.frozen
    ahead = 0 if wake else room.schedule.input_ticks(room.clock(), core.frozen)
    room.inbox.append((client.user, client, Stamped(core.tick + ahead, message)))
    if wake:
        room.on_input()


def wakes_the_loop(room: Room) -> bool:
    """Whether something in the inbox needs a boundary of its own (not a lazy request)."""
    return any(not isinstance(entry[2], Stamped) for entry in room.inbox)


def take_for_call(room: Room, ticks: int) -> list[InCall]:
    """The inbox's lazy requests, from its front, that the call of ``ticks`` ticks about to
    start applies inside its ticks; those due at the core's tick or before are applied now
    (the physics passed them while the loop slept), the first other entry ends them."""
    core, inbox = room.core, room.inbox
    start, end, last = core.tick, core.tick + ticks, core.tick
    taken: list[InCall] = []
    while inbox and isinstance(inbox[0][2], Stamped):
        user_id, client, stamped = inbox[0]
        member = room.users.get(user_id)
        if member is None or client is None or member.client is not client or client.closed:
            inbox.popleft()  # gone, or resumed by a newer connection: as Room._apply_inbox
            continue
        tick = max(stamped.tick, last)  # never before one ahead of it
        if tick <= start:
            room._apply_inbox(room.clock(), 1)
            continue
        if tick >= end:
            break
        message, move = stamped.message, None
        if not isinstance(message, wire.Ping):
            move = core.move_of(Requested(tick, user_id, on_micrometre_grid(message)))
            if move is None:
                break  # a refusal, a change of mode: at a boundary of its own
        taken.append(InCall(tick, client, message, move))
        inbox.popleft()
        last = tick
    return taken


def moves(taken: Sequence[InCall]) -> list[Move]:
    return [entry.move for entry in taken if entry.move is not None]


def answer_pings(room: Room, taken: Sequence[InCall]) -> None:
    """The pings a committed call applied, answered with their ticks' time (SPEC §7.4)."""
    tick_s = room.core.tick_s
    for entry in taken:
        ping = entry.message
        if isinstance(ping, wire.Ping) and not entry.client.closed:
            room.pong(entry.client, ping, entry.tick * tick_s)


def put_back(room: Room, taken: Sequence[InCall]) -> None:
    """A failed call applied nothing: its lazy requests wait again, at the inbox's front."""
    for entry in reversed(taken):
        message = entry.message if entry.move is None else entry.move.entry.message
        room.inbox.appendleft((entry.client.user, entry.client, Stamped(entry.tick, message)))
