"""rooms.rates: a person's request buckets outlive its connections, so a client closed for rate
that joins again gets no new burst (SPEC §6.14; docs/performance/abuse.md, the grabs and the
flood); the release of a grab that passed is free; what the room keeps of them is bounded."""

from collections import Counter

import pytest
from driver import FakeClock, drain, join, make_room, top_node

import wire
from rooms import RoomConfig
from rooms.inputs import Requested
from rooms.members import Member
from rooms.rates import RateLedger, Rates, Strikes, TokenBucket

GRAB_RATE, GRAB_BURST, STRIKES = 10.0, 20.0, 50
PING_RATE, PING_BURST = 125.0, 125.0


GRABS = (wire.Grab(seq=1, node=top_node()), wire.Release(seq=2))
PINGS = (wire.Ping(seq=3, time_s=0.0),)


def _storm(room, clock, seconds: float, leave: str, messages=GRABS, batch: int = 2):
    """A trainee sends ``messages`` over and over for ``seconds``, ``batch`` requests at each
    instant (2 ms apart), joining again each time it is closed (as the bench's abuser does),
    its old connection gone ``leave``; the requests that passed the rate check by type, the
    joins, and the cycles after which the stormer held a grab."""
    client, joins = join(room, "storm"), 1
    end, passed, held = clock.now + seconds, Counter(), 0
    while clock.now < end:
        for k in range(batch):
            message = messages[k % len(messages)]
            if not room.refused_for_rate(client, message.type, message.seq):  # as the socket
                room.submit(client, message, checked=True)
                passed[message.type] += 1
        if client.closed is not None:
            room.leave(client, leave)
            room.run_cycle()
            client, joins = join(room, "storm"), joins + 1
        clock.now += 0.002
        room.run_cycle()
        held += room.grab_node(client.user) is not None
        drain(client)
    return passed, joins, held


def _room(clock):
    return make_room(clock, grab_rate_per_s=GRAB_RATE, grab_burst=GRAB_BURST,
                     rate_strikes=STRIKES)  # fmt: skip


def test_a_stormer_that_rejoins_when_closed_gets_no_new_burst():
    for leave in ("dropped", "left"):  # resumed as itself, or a new member of the same person
        clock = FakeClock()
        room = _room(clock)
        passed, joins, held = _storm(room, clock, seconds=2.0, leave=leave)
        assert joins > 10  # it was closed for rate and came back, again and again
        assert passed["grab"] <= GRAB_BURST + GRAB_RATE * 2.0 + 1
        # Each grab let through is released in its cycle: the release that ends it is free.
        assert passed["release"] == passed["grab"] and held == 0
        applied = [e for e in room.core.log if isinstance(e, Requested)]
        assert 0 < len(applied) <= passed.total()


def test_a_ping_flood_read_in_batches_gets_no_new_burst_when_it_rejoins():
    clock = FakeClock()
    room = make_room(clock, ping_rate_per_s=PING_RATE, ping_burst=PING_BURST,
                     rate_strikes=STRIKES)  # fmt: skip
    # The socket hands the room what it read at once: refusals in a row, at one instant.
    passed, joins, _ = _storm(room, clock, seconds=1.0, leave="dropped", messages=PINGS,
                              batch=4 * STRIKES)  # fmt: skip
    assert joins > 10
    assert passed["ping"] <= PING_BURST + PING_RATE * 1.0 + 1


def test_another_person_has_buckets_of_its_own():
    clock = FakeClock()
    room = _room(clock)
    _storm(room, clock, seconds=0.5, leave="dropped")
    ana = join(room, "ana")
    assert [ana.allowed("grab", clock()) for _ in range(int(GRAB_BURST))] == [None] * 20
    assert ana.allowed("grab", clock()) is not None


def test_only_the_release_of_a_grab_that_passed_is_free():
    rates = Rates(RoomConfig(grab_rate_per_s=1.0, grab_burst=1.0, rate_burst=2.0), 0.0)
    assert rates.over("release", 0.0) is None  # no grab open: it takes the grab token
    assert rates.over("grab", 0.0) == "more than 1 grab requests per second"
    assert rates.over("grab", 1.0) is None
    assert rates.over("release", 1.0) is None  # ends it: no token, not even the connection's
    assert rates.over("release", 1.0) == "more than 1 grab requests per second"


def _member(user: int, person: str, connected: bool) -> Member:
    return Member(user, person, "trainee", object() if connected else None, person=person)


def test_rested_buckets_of_the_gone_are_forgotten_and_those_held_are_not():
    config = RoomConfig(grab_rate_per_s=GRAB_RATE, grab_burst=GRAB_BURST)
    ledger = RateLedger(config)
    ana, bo = _member(1, "ana", True), _member(2, "bo", False)  # bo dropped: resumable
    held = ledger.rates_for(ana, [ana, bo], 0.0)
    gone = ledger.rates_for(bo, [ana, bo], 0.0)
    assert held.over("grab", 0.0) is None and gone.over("grab", 0.0) is None
    refill_s = 1.0 / GRAB_RATE
    # Not yet refilled: kept, and handed back as they were.
    assert ledger.rates_for(bo, [ana, bo], refill_s / 2) is gone and len(ledger) == 2
    # bo has left; refilled, its buckets are forgotten (full ones are a newcomer's), while
    # ana's connection holds hers.
    cy = _member(3, "cy", False)
    ledger.rates_for(cy, [ana, cy], 2 * refill_s)
    assert len(ledger) == 2 and ledger.rates_for(ana, [ana, cy], 2 * refill_s) is held
    bo_again = _member(4, "bo", False)
    fresh = ledger.rates_for(bo_again, [ana, cy, bo_again], 2 * refill_s)
    assert fresh is not gone and fresh.kind_buckets["grab"].tokens == GRAB_BURST


def test_a_bucket_is_full_once_it_has_refilled_its_burst():
    rates = Rates(RoomConfig(ping_rate_per_s=4.0, ping_burst=2.0), 0.0)
    assert rates.full_at(0.0)
    assert rates.over("ping", 0.0) is None and not rates.full_at(0.0)
    assert not rates.full_at(0.2) and rates.full_at(0.25)


@pytest.mark.parametrize("later", [0.5, 10.0, float("inf"), float("nan")])
def test_a_bucket_refills_at_its_rate_up_to_its_burst_and_no_further(later):
    bucket = TokenBucket(rate=2.0, burst=3.0, now=0.0)
    assert [bucket.take(0.0) for _ in range(4)] == [True, True, True, False]
    assert bucket.take(later)  # 0.5 s: one token back; later: the whole burst, never more
    assert bucket.tokens == (0.0 if later == 0.5 else 2.0) and bucket.updated is later


def test_a_refused_requests_wait_is_until_each_of_its_buckets_holds_a_token():
    clock = FakeClock()
    rates = Rates(RoomConfig(rate_limit_per_s=100, rate_burst=1, grab_rate_per_s=4,
                             grab_burst=1), clock())  # fmt: skip
    assert rates.wait_s("grab", clock()) == 0.0
    assert rates.over("grab", clock()) is None  # both buckets emptied
    person_s, grab_s = rates.wait_s("ping", clock()), rates.wait_s("grab", clock())
    assert 0.01 < person_s < grab_s  # the grab's own bucket refills slowest
    clock.now += grab_s  # read exactly then, the token is there despite the clock's rounding
    assert rates.wait_s("grab", clock()) == 0.0
    assert rates.over("grab", clock()) is None


def test_a_connections_hold_is_spent_once_and_bounded_by_the_strike_window():
    strikes = Strikes(limit=3, window_s=2.0)
    assert strikes.held_s(10.0) == 0.0
    strikes.hold(10.0, 0.25)
    strikes.hold(10.0, 0.1)  # a shorter one does not cut a hold short
    assert strikes.held_s(10.05) == pytest.approx(0.2) and strikes.held_s(10.05) == 0.0
    strikes.hold(10.0, float("inf"))  # a rate of 0: read again within the window
    assert strikes.held_s(10.0) == 2.0
