"""A room whose engine keeps failing freezes itself and says why (issue 16).

Every failed cycle used to be logged and retried, forever: a room whose engine raises each
cycle (a body that blew up, a bug) then fails 250 times a second while its users see it stuck
with no word. After ``max_engine_failures`` cycles in a row fail, the room is frozen, as an
instructor's ``freeze`` would, and every client is told on the wire as it is (no new message,
SPEC §7.8): a ``room_changed`` ``freeze`` from ``user`` 0 with ``seq`` 0, the server itself,
then an ``error`` ``internal`` whose message gives the reason. The room's REST figures show it
(``engine_failed``). An instructor may ``reset`` or ``resume``; the first cycle that runs clears
the reason, and a resumed room that fails again freezes at its next failure.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import wire

from .delivery import deliver
from .outputs import Send, clip

if TYPE_CHECKING:
    from .room import Room

SERVER_USER = 0  # no client's id (they start at 1): the server itself (SPEC §7.8)


class EngineFailures:
    """Cycles in a row whose engine failed, and the reason a room froze for them."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.in_row = 0
        self.reason: str | None = None

    def succeeded(self) -> None:
        self.in_row = 0
        self.reason = None

    def failed(self, error: BaseException | None) -> str | None:
        """Count a failure; the reason to freeze when this one is the limit's (or past it)."""
        self.in_row += 1
        if self.in_row < self.limit:
            return None
        kind = type(error).__name__ if error is not None else "an unknown error"
        # The exception's type only: its text may hold paths or values nobody should see.
        return clip(f"the simulation failed {self.in_row} cycles in a row ({kind}); the room "
                    "is frozen: an instructor may reset or resume it")  # fmt: skip


def engine_failed(room: Room, error: BaseException | None) -> None:
    """One of ``room``'s cycles failed: the ``max_engine_failures``-th in a row freezes it."""
    room.stats.engine_failures += 1
    reason = room.failures.failed(error)
    if reason is not None:
        freeze_for_failures(room, reason)


def freeze_for_failures(room: Room, reason: str) -> None:
    """Freeze ``room`` and tell every client why (the module docstring)."""
    if room.core.frozen:
        return  # frozen already: it was told, or its instructor froze it
    room.failures.reason = reason
    room.core.frozen = True
    room.stats.pause()
    core = room.core
    changed = wire.RoomChanged(user=SERVER_USER, seq=0, change="freeze", tick=core.tick,
                               settings=core.settings())  # fmt: skip
    deliver(room, Send(changed))
    deliver(room, Send(wire.Error(seq=None, code="internal", message=reason)))
