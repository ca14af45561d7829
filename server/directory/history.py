"""The "never owned twice" check over a lease history (issue 21 item 3): each lease (a room's
fence) holds the room from its claim until its release, or until its last expiry when it was
lost or is still held; no two leases of one room may hold it at the same moment.
"""

from __future__ import annotations

from dataclasses import dataclass

from .contract import CLAIM, LOST, RELEASE, LeaseEvent


@dataclass(frozen=True)
class Tenure:
    """``worker_id`` held ``room_id`` under ``fence`` from ``start`` to ``end`` (the
    directory's clock)."""

    room_id: str
    worker_id: str
    fence: int
    start: float
    end: float


def tenures(events: list[LeaseEvent]) -> list[Tenure]:
    """Each lease's tenure, by room and start."""
    spans: dict[tuple[str, int], list] = {}
    for event in events:
        key = (event.room_id, event.fence)
        span = spans.setdefault(key, [event.worker_id, event.at, event.expires_at])
        if event.kind == CLAIM:
            span[1] = min(span[1], event.at)
        if event.kind == RELEASE:
            span[2] = event.at
        elif event.kind == LOST:
            span[2] = min(span[2], event.expires_at)
        else:
            span[2] = max(span[2], event.expires_at)
    found = [Tenure(room, worker, fence, start, end)
             for (room, fence), (worker, start, end) in spans.items()]  # fmt: skip
    return sorted(found, key=lambda t: (t.room_id, t.start, t.fence))


def owned_twice(events: list[LeaseEvent]) -> list[tuple[Tenure, Tenure]]:
    """The pairs of leases of one room that overlapped (none, when the directory is right)."""
    found = []
    held: dict[str, Tenure] = {}
    for tenure in tenures(events):
        before = held.get(tenure.room_id)
        if before is not None and tenure.start < before.end:
            found.append((before, tenure))
        if before is None or tenure.end > before.end:
            held[tenure.room_id] = tenure
    return found
