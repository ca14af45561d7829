"""Who joined and left a room, told to each client coalesced (SPEC §7.5, protocol 7).

Telling every change to every member costs n² messages when a class of n joins at once (a
join of 300 observers was 32,000 ``user_joined`` and as many ``user_left``, each a frame of its
own: docs/performance/abuse.md, the joins). A :class:`Roster` logs the changes instead and a
client gets them in one ``roster`` message when the roster is flushed: at the first send after
``roster_interval_s`` has passed since the last flush, and before any other message to everyone
(so a client hears of a user before any event that names it, SPEC §7.5). Each client gets the
changes since it was last told (its welcome, or the previous flush); clients told up to the
same change get the same text, encoded once. No clock and no socket: the shell says when.
"""

from __future__ import annotations

from collections.abc import Iterable

import wire

from .clients import Client

_MAX_ITEMS = int(wire.LIMITS["max_roster_items"])

Change = wire.User | wire.Departure


def roster_texts(changes: Iterable[Change]) -> list[str]:
    """The canonical texts of :func:`roster_messages`, from each change's entry written once
    (wire.user_json, wire.departure_json: a flush tells many groups of clients overlapping
    spans of the log)."""
    return [
        wire.roster_text([wire.user_json(u) for u in m.joined],
                         [wire.departure_json(g) for g in m.left])
        for m in roster_messages(changes)
    ]  # fmt: skip


def roster_messages(changes: Iterable[Change]) -> list[wire.Roster]:
    """``changes`` in order as ``roster`` messages of at most ``max_roster_items`` a list: a
    message ends where its ``left`` would name a user before its ``joined`` (a receiver applies
    ``joined`` first), or where a list is full."""
    messages: list[wire.Roster] = []
    joined: list[wire.User] = []
    left: list[wire.Departure] = []
    for change in changes:
        if isinstance(change, wire.User):
            if left or len(joined) == _MAX_ITEMS:
                messages.append(wire.Roster(joined=joined, left=left))
                joined, left = [], []
            joined.append(change)
        else:
            if len(left) == _MAX_ITEMS:
                messages.append(wire.Roster(joined=joined, left=left))
                joined, left = [], []
            left.append(change)
    if joined or left:
        messages.append(wire.Roster(joined=joined, left=left))
    return messages


class Roster:
    """A room's changes of membership not yet told to every client (the module docstring)."""

    def __init__(self, interval_s: float, now: float) -> None:
        if not interval_s >= 0:  # NaN too
            raise ValueError(f"roster_interval_s: expected seconds >= 0, got {interval_s!r}")
        self.interval_s = float(interval_s)
        self.flushed_at = now
        self._base = 0  # the number of the first change in _log
        self._log: list[Change] = []
        self._told: dict[Client, int] = {}  # how many changes each client has been told

    @property
    def pending(self) -> bool:
        return bool(self._log)

    def joined(self, user: wire.User) -> None:
        self._log.append(user)

    def left(self, departure: wire.Departure) -> None:
        self._log.append(departure)

    def welcomed(self, client: Client) -> None:
        """``client``'s welcome lists the members as they are now: it is told every change so
        far."""
        self._told[client] = self._base + len(self._log)

    def due(self, now: float) -> bool:
        """Whether a send at ``now`` flushes: changes wait and the interval has passed."""
        return bool(self._log) and now - self.flushed_at >= self.interval_s

    def flush(self, clients: Iterable[Client], now: float) -> None:
        """Tell each of ``clients`` the changes it has not been told; then none wait."""
        end = self._base + len(self._log)
        by_told: dict[int, list[Client]] = {}
        for client in clients:
            by_told.setdefault(self._told.get(client, self._base), []).append(client)
        for told, group in by_told.items():
            texts = roster_texts(self._log[told - self._base :])
            for client in group:
                for text in texts:
                    client.send_text(text)
        self._told = {client: end for group in by_told.values() for client in group}
        self._base, self._log = end, []
        self.flushed_at = now
