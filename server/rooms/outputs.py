"""What a room's core says it did, for the shell to deliver (:mod:`rooms.core`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import wire

_MAX_LOCK_NODES = int(wire.LIMITS["max_lock_nodes"])
_MAX_MESSAGE = int(wire.LIMITS["max_error_message_bytes"])


@dataclass(frozen=True)
class Send:
    """Deliver ``message`` to ``to`` (a user), or to every connected user but ``exclude``."""

    message: wire.Message
    to: int | None = None
    exclude: int | None = None


@dataclass(frozen=True)
class SnapshotAll:
    """Every connected user gets a snapshot of the state now (SPEC §6.9, after a reset)."""


@dataclass(frozen=True)
class Removed:
    """``user`` was removed by an instructor: close its connection with ``reason``."""

    user: int
    reason: str


@dataclass(frozen=True)
class Arrived:
    """``user`` joined: everyone else is told in a ``roster`` (SPEC §7.5, rooms.roster)."""

    user: wire.User


@dataclass(frozen=True)
class Departed:
    """A user left: everyone is told in a ``roster`` (SPEC §7.5, rooms.roster)."""

    departure: wire.Departure


Output = Send | SnapshotAll | Removed | Arrived | Departed


def clip(text: str, limit: int = _MAX_MESSAGE) -> str:
    """``text`` cut to what an error message may carry (SPEC §9.1)."""
    return text.encode("utf-8")[:limit].decode("utf-8", "ignore")


def lock_messages(user: int, held: bool, nodes: np.ndarray) -> list[wire.Lock]:
    """The ``lock`` events of a lease taken or ended, in chunks the wire allows (SPEC §7.7)."""
    return [
        wire.Lock(user=user, held=held, nodes=tuple(int(n) for n in nodes[i : i + _MAX_LOCK_NODES]))
        for i in range(0, len(nodes), _MAX_LOCK_NODES)
    ]
