"""What a room's core applies, stamped with the tick at which it applies: the input log.

The core (:mod:`rooms.core`) is a state machine over these, so a room's starting state and its
log give its state at every tick, on any run (docs/decisions/room-core.md). Decisions that hang
on wall time (a dropped user's grace ran out, a lease saw no activity) are made by the room's
shell and enter the log as inputs like any other, so replaying a log needs no clock.

A log is written as JSON lines (:func:`dumps`, :func:`loads`): requests in their wire form
(SPEC §6), so a log recorded with one protocol version reads back with the same decoder.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, fields, replace

import wire

#: Why a user leaves (SPEC §7.3's reasons, plus "dropped": gone but resumable, SPEC §6.1);
#: "removed" here is an invitation revoked over REST (an instructor's remove_user is a request).
LEAVE_REASONS = ("dropped", "left", "disconnected", "timeout", "removed")


@dataclass(frozen=True)
class Joined:
    """A new user ``user`` (the next free id), ``name``, ``role``."""

    tick: int
    user: int
    name: str
    role: str


@dataclass(frozen=True)
class Left:
    """``user`` left for ``reason`` (LEAVE_REASONS): "dropped" keeps the user, ends its grab."""

    tick: int
    user: int
    reason: str


@dataclass(frozen=True)
class Requested:
    """``user`` sent ``message``, a request of SPEC §6 its role may send."""

    tick: int
    user: int
    message: wire.Message


@dataclass(frozen=True)
class LeaseExpired:
    """``user``'s lease saw no activity for the room's ``lease_timeout_s``."""

    tick: int
    user: int


Input = Joined | Left | Requested | LeaseExpired


def on_micrometre_grid(message: wire.Message) -> wire.Message:
    """``message`` with a drag's target on the 1 µm grid (SPEC §6.3): far finer than a hand or
    the wire's position quanta, and the grid a recording stores as whole micrometres, a fifth
    of a target's full doubles (docs/decisions/recording.md)."""
    if not isinstance(message, wire.Drag):
        return message
    x, y, z = message.target_m
    grid = (round(x * 1e6) / 1e6, round(y * 1e6) / 1e6, round(z * 1e6) / 1e6)
    if type(message) is wire.Drag and _DRAG_FIELDS == ("seq", "target_m"):
        return wire.Drag(seq=message.seq, target_m=grid)  # replace's message, without its walk
    return replace(message, target_m=grid)


_DRAG_FIELDS = tuple(field.name for field in fields(wire.Drag))


def dumps(entries: Iterable[Input]) -> str:
    """The log as JSON lines, one entry a line."""
    return "".join(json.dumps(_to_dict(entry), separators=(",", ":")) + "\n" for entry in entries)


def loads(text: str) -> list[Input]:
    """A log written by :func:`dumps`. ValueError names the line of a bad entry."""
    entries = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            entries.append(_from_dict(json.loads(line)))
        except (KeyError, TypeError, ValueError, wire.ProtocolError) as error:
            raise ValueError(f"input log line {number}: {error}") from None
    return entries


def _to_dict(entry: Input) -> dict:
    if isinstance(entry, Joined):
        return {"tick": entry.tick, "joined": entry.user, "name": entry.name, "role": entry.role}
    if isinstance(entry, Left):
        return {"tick": entry.tick, "left": entry.user, "reason": entry.reason}
    if isinstance(entry, LeaseExpired):
        return {"tick": entry.tick, "lease_expired": entry.user}
    message = json.loads(wire.encode_control(entry.message))
    return {"tick": entry.tick, "user": entry.user, "request": message}


def _from_dict(item: dict) -> Input:
    tick = _count(item["tick"], "tick")
    if "joined" in item:
        return Joined(tick, _count(item["joined"], "user"), str(item["name"]), str(item["role"]))
    if "left" in item:
        if item["reason"] not in LEAVE_REASONS:
            raise ValueError(f"reason: expected one of {LEAVE_REASONS}, got {item['reason']!r}")
        return Left(tick, _count(item["left"], "user"), item["reason"])
    if "lease_expired" in item:
        return LeaseExpired(tick, _count(item["lease_expired"], "user"))
    text = json.dumps(item["request"], separators=(",", ":"))
    return Requested(tick, _count(item["user"], "user"), wire.decode_control(text, "client"))


def _count(value, name: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise ValueError(f"{name}: expected an integer >= 0, got {value!r}")
    return value
