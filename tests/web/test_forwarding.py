"""web.forwarding's placement: a burst of new rooms spreads over the workers before their next
heartbeat tells how loaded each became (issue 21 item 1)."""

from __future__ import annotations

from collections import Counter

from directory import WorkerPresence
from web.forwarding import Placement


def _worker(worker_id: str, load: float, rooms: int, seen_at: float = 1.0) -> WorkerPresence:
    return WorkerPresence(worker_id, "", "", load, rooms, seen_at)


def test_a_burst_of_rooms_spreads_over_idle_workers():
    placement = Placement()
    workers = [_worker("w0", 0.0, 0), _worker("w1", 0.0, 0)]
    chosen = Counter(placement.choose(workers).worker_id for _ in range(6))
    assert chosen == {"w0": 3, "w1": 3}


def test_rooms_sent_count_as_the_workers_load_per_room_until_its_next_heartbeat():
    placement = Placement()
    busy, idle = _worker("w0", 1.0, 2), _worker("w1", 0.5, 1)
    picks = [placement.choose([busy, idle]).worker_id for _ in range(3)]
    # w1 counts as 1.0 core with 2 rooms after the first, as w0 does: w0 (by id), then w1
    assert picks == ["w1", "w0", "w1"]
    # A heartbeat (a new seen_at) says what the worker now holds: the count starts again.
    assert placement.choose([busy, _worker("w1", 0.5, 1, seen_at=2.0)]).worker_id == "w1"
