"""web.takeover: which rooms are orphaned, and which worker takes a room (issue 21 item 3)."""

from __future__ import annotations

from directory import Lease, WorkerPresence
from store.rooms import CLOSED, OPEN, RoomRecord
from web.takeover import least_loaded, orphans


def _record(room_id: str, state: str = OPEN) -> RoomRecord:
    return RoomRecord(id=room_id, owner_id="op", state=state, source={}, material=None,
                      options={}, created_at=0.0, opened_at=0.0)  # fmt: skip


def _worker(worker_id: str, load: float, rooms: int = 0) -> WorkerPresence:
    return WorkerPresence(worker_id, f"http://{worker_id}", f"http://{worker_id}", load, rooms)


def test_an_open_room_without_a_live_lease_is_orphaned():
    records = [_record("a"), _record("b"), _record("c", CLOSED), _record("d")]
    leases = [Lease("b", "w1", 3, 1e12)]
    assert orphans(records, leases, skip={"d"}) == ["a"]


def test_the_least_loaded_worker_takes_the_room_then_the_one_with_fewer_rooms():
    busy, idle = _worker("w0", 0.9), _worker("w1", 0.2)
    assert least_loaded([busy, idle]) == idle
    # Idle workers' loads differ by noise (a heartbeat's CPU): to a tenth of a core they tie.
    one, none = _worker("w0", 0.02, rooms=1), _worker("w1", 0.04, rooms=0)
    assert least_loaded([one, none]) == none
    assert least_loaded([_worker("w1", 0.0), _worker("w0", 0.0)]).worker_id == "w0"
    assert least_loaded([]) is None
