"""The "never owned twice" check finds leases of one room that overlapped, and none where each
lease ended (released, or lost at its expiry) before the next was claimed."""

from directory import LeaseEvent, owned_twice, tenures
from directory.history import Tenure


def _event(kind, worker, fence, at, expires_at, room="r1"):
    return LeaseEvent(room, worker, fence, kind, at, expires_at)


def test_a_lease_holds_from_its_claim_to_its_release_or_its_last_expiry():
    events = [
        _event("claim", "w1", 1, 0.0, 5.0), _event("renew", "w1", 1, 1.0, 6.0),
        _event("release", "w1", 1, 2.5, 2.5),
        _event("claim", "w2", 2, 3.0, 8.0), _event("renew", "w2", 2, 4.0, 9.0),
        _event("lost", "w2", 2, 12.0, 9.0), _event("claim", "w3", 3, 12.0, 17.0),
        _event("claim", "w1", 1, 0.5, 5.5, room="r2"),
    ]  # fmt: skip
    assert tenures(events) == [
        Tenure("r1", "w1", 1, 0.0, 2.5), Tenure("r1", "w2", 2, 3.0, 9.0),
        Tenure("r1", "w3", 3, 12.0, 17.0), Tenure("r2", "w1", 1, 0.5, 5.5),
    ]  # fmt: skip
    assert owned_twice(events) == []


def test_overlapping_leases_of_one_room_are_found():
    events = [
        _event("claim", "w1", 1, 0.0, 5.0), _event("renew", "w1", 1, 4.0, 9.0),
        _event("claim", "w2", 2, 6.0, 11.0),  # while w1's renewal still held it
        _event("claim", "w3", 1, 6.0, 11.0, room="r2"),
    ]  # fmt: skip
    assert owned_twice(events) == [
        (Tenure("r1", "w1", 1, 0.0, 9.0), Tenure("r1", "w2", 2, 6.0, 11.0))
    ]


def test_a_lease_inside_a_longer_one_is_found():
    events = [
        _event("claim", "w1", 1, 0.0, 20.0), _event("claim", "w2", 2, 2.0, 4.0),
        _event("release", "w2", 2, 4.0, 4.0), _event("claim", "w3", 3, 10.0, 12.0),
    ]  # fmt: skip
    assert [(a.fence, b.fence) for a, b in owned_twice(events)] == [(1, 2), (1, 3)]
