"""rooms.refusals: a rate refusal's kept encoding is exactly wire's, and the rate check
answers, counts and closes as SPEC §6.14 says (SPEC §4.1, §6.14)."""

from collections import Counter

import pytest
from driver import FakeClock, drain, join, make_room

import wire
from rooms import RoomConfig
from rooms.clients import Client
from rooms.outputs import clip
from rooms.refusals import over_rate, rate_limited_text

MESSAGES = ["more than 200 requests per second", "more than 125 drag requests per second",
            "é" * 600]  # fmt: skip


@pytest.mark.parametrize("message", MESSAGES)
@pytest.mark.parametrize("seq", [None, 0, 1, 42, int(wire.LIMITS["max_seq"])])
def test_a_rate_refusal_is_the_canonical_error(seq, message):
    expected = wire.encode_control(wire.Error(seq=seq, code="rate_limited", message=clip(message)))
    assert rate_limited_text(seq, message) == expected
    decoded = wire.decode_control(expected, sender="server")
    assert (decoded.seq, decoded.code) == (seq, "rate_limited")


def _client(clock, **config):
    return Client(1, "ana", "trainee", RoomConfig(**config), node_count=4, threshold=1e-6,
                  clock=clock)  # fmt: skip


def test_over_rate_answers_each_refusal_then_closes_after_the_strikes():
    clock, errors = FakeClock(), Counter()
    client = _client(clock, rate_limit_per_s=10, rate_burst=2, rate_strikes=3)
    assert [over_rate(client, "ping", k, clock(), errors) for k in range(4)] == [
        False, False, True, True]  # fmt: skip
    refusals = [wire.decode_control(text, sender="server") for text in client.outbox]
    assert [(e.seq, e.code) for e in refusals] == [(2, "rate_limited"), (3, "rate_limited")]
    clock.now += 0.15  # a token back: the request passes, and the strikes stay
    assert not over_rate(client, "ping", 4, clock(), errors) and len(client.rate_strikes) == 2
    assert over_rate(client, "ping", 5, clock(), errors) and client.closed is None  # the 3rd
    assert over_rate(client, "ping", 6, clock(), errors)  # the 4th within the window: closed
    assert client.closed is not None and client.closed.code == wire.CLOSE_CODES["protocol_error"]
    assert errors["rate_limited"] == 4


def test_refusals_older_than_the_window_are_not_strikes():
    clock, errors = FakeClock(), Counter()
    client = _client(clock, rate_limit_per_s=1, rate_burst=1, rate_strikes=3,
                     rate_strike_window_s=2.0)  # fmt: skip
    for _ in range(30):  # three refusals a second, each second's token let through
        assert not over_rate(client, "ping", 1, clock(), errors)
        assert [over_rate(client, "ping", 2, clock(), errors) for _ in range(3)] == [True] * 3
        clock.now += 1.0 if client.closed is None else 0.0
        if client.closed is not None:
            break
    assert client.closed is not None  # six within two seconds: more than three
    clock = FakeClock()
    # Its bucket refills in a quarter of a second, so its holds are not in a row either.
    slow = _client(clock, rate_limit_per_s=4, rate_burst=1, rate_strikes=3,
                   rate_strike_window_s=2.0)  # fmt: skip
    for _ in range(30):  # one refusal a second: never more than three within two seconds
        over_rate(slow, "ping", 1, clock(), errors)
        over_rate(slow, "ping", 2, clock(), errors)
        clock.now += 1.0
    assert slow.closed is None


def test_a_flood_whose_tokens_come_back_between_refusals_is_closed_after_its_strikes():
    # A ping flood read in small batches: a ping token comes back every 8 ms, so a request
    # passes between refusals; counted in a row, the strikes never reached their limit and
    # every refusal was answered, as fast as the flood came (docs/decisions/rate-strikes.md).
    clock, errors = FakeClock(), Counter()
    strikes = 50
    client = _client(clock, ping_rate_per_s=125, ping_burst=125, rate_strikes=strikes)
    answered = 0
    for _ in range(5000):  # 4,000 pings a second for up to 1.25 s
        if client.closed is not None:
            break
        over_rate(client, "ping", 1, clock(), errors)
        answered += sum(1 for text in client.outbox if isinstance(text, str))
        client.outbox.clear()
        clock.now += 0.00025
    assert client.closed is not None and client.closed.code == wire.CLOSE_CODES["protocol_error"]
    assert errors["rate_limited"] == strikes + 1 and answered == strikes


def test_each_kind_has_its_own_bucket_besides_the_connections():
    clock, errors = FakeClock(), Counter()
    client = _client(clock, grab_rate_per_s=1, grab_burst=1)
    assert not over_rate(client, "grab", 1, clock(), errors)
    assert not over_rate(client, "release", 2, clock(), errors)  # ends the grab: free
    assert over_rate(client, "release", 3, clock(), errors)  # grab and release share one
    assert not over_rate(client, "drag", 3, clock(), errors)


def test_a_room_checks_a_request_once_whether_by_its_head_or_decoded():
    clock = FakeClock()
    room = make_room(clock, rate_limit_per_s=10, rate_burst=2, ping_burst=2)
    ana = join(room, "ana")
    drain(ana)
    assert not room.refused_for_rate(ana, "ping", 1)  # the transport read its head
    room.submit(ana, wire.Ping(seq=1, time_s=0.0), checked=True)  # not taken again
    room.submit(ana, wire.Ping(seq=2, time_s=0.0))  # decoded first: checked here
    assert room.refused_for_rate(ana, "ping", 3)
    room.run_cycle()  # the refusal is answered at once, the pings at the boundary
    answers = [m for m in drain(ana) if getattr(m, "type", None) in ("pong", "error")]
    assert [(m.type, m.seq) for m in answers] == [("error", 3), ("pong", 1), ("pong", 2)]
    assert room.stats.errors["rate_limited"] == 1


def test_a_refusal_holds_the_connections_reads_until_its_tokens_are_back():
    clock, errors = FakeClock(), Counter()
    client = _client(clock, ping_rate_per_s=125, ping_burst=1, rate_strikes=3)
    assert not over_rate(client, "ping", 1, clock(), errors)
    assert client.rate_strikes.held_s(clock()) == 0.0  # let through: nothing held
    assert over_rate(client, "ping", 2, clock(), errors)
    held = client.rate_strikes.held_s(clock())
    assert held == pytest.approx(client.rates.wait_s("ping", clock())) and held > 0
    clock.now += held
    assert not over_rate(client, "ping", 3, clock(), errors)  # read after the hold: passes


def _read_held(client, clock, messages, errors, reads: int) -> int:
    """``client`` sends ``messages`` over and over, read as web.socket does: after a refusal,
    the next once the hold is over; the requests read until it is closed (or ``reads``)."""
    for k in range(reads):
        if client.closed is not None:
            return k
        over_rate(client, messages[k % len(messages)], k, clock(), errors)
        client.outbox.clear()  # its transport keeps up
        clock.now += client.rate_strikes.held_s(clock())
    return reads


def test_a_grab_storm_held_at_its_rate_is_closed_once_held_for_a_window_in_a_row():
    # Its refusals (one per grab token, ten a second) never reach the strikes; held at the grab
    # rate it would stay for as long as it sent (docs/decisions/stormer-reads-held.md).
    clock, errors = FakeClock(), Counter()
    client = _client(clock, grab_rate_per_s=10, grab_burst=20, rate_strikes=200,
                     rate_strike_window_s=5.0)  # fmt: skip
    start = clock.now
    read = _read_held(client, clock, ["grab", "release"], errors, 10_000)
    assert client.closed is not None and client.closed.code == wire.CLOSE_CODES["protocol_error"]
    assert errors["rate_limited"] < 200 and 5.0 < clock.now - start < 5.5 and read < 200


def test_a_burst_past_a_bucket_is_held_a_moment_and_goes_on():
    clock, errors = FakeClock(), Counter()
    client = _client(clock, drag_rate_per_s=125, drag_burst=125, rate_strike_window_s=5.0)
    _read_held(client, clock, ["drag"], errors, 300)  # a burst of 300 drags at once
    assert errors["rate_limited"] > 0 and client.closed is None
    for _ in range(600):  # then 60 a second for 10 s: never refused, never closed
        clock.now += 1 / 60
        assert not over_rate(client, "drag", 1, clock(), errors) and client.closed is None
