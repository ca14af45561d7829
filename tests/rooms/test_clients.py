"""rooms.clients: keyed messages hold one place in a slow client's queue; per-kind limits; a
stale frame replaced by a fresh snapshot once before too_slow."""

import numpy as np
from driver import FakeClock

import wire
from rooms import RoomConfig
from rooms.clients import Client


def _client(**config) -> Client:
    return Client(1, "w", "observer", RoomConfig(**config), node_count=8, threshold=1e-6,
                  clock=lambda: 0.0)  # fmt: skip


def test_a_keyed_message_replaces_the_one_of_its_key_still_waiting():
    client = _client()
    client.send_text("head")
    for tick in range(100):  # a hundred sends' forces while the client reads nothing
        client.send_text(f"forces {tick}", key="forces")
        if tick % 50 == 0:
            client.send_text(f"event {tick}")
    assert list(client.outbox) == ["head", "forces 99", "event 0", "event 50"]
    for _ in range(2):  # the transport writes "head", then "forces 99"
        client.written(client.next_item())
    client.send_text("forces 100", key="forces")  # the last one went: this one queues anew
    assert list(client.outbox) == ["event 0", "event 50", "forces 100"]


def test_the_head_is_never_replaced_it_may_be_being_written():
    client = _client()
    client.send_text("stats 1", key="stats")
    client.send_text("stats 2", key="stats")
    assert list(client.outbox) == ["stats 1", "stats 2"]


def test_each_kind_has_its_own_bucket_on_top_of_the_clients():
    client = _client(grab_rate_per_s=1.0, grab_burst=2.0)
    assert [client.allowed("grab", 0.0) for _ in range(2)] == [None, None]
    assert client.allowed("release", 0.0) is None  # it ends a grab that passed: free
    assert client.allowed("release", 0.0) == "more than 1 grab requests per second"
    assert client.allowed("drag", 0.0) is None  # another kind's bucket
    assert client.allowed("grab", 1.0) is None  # refilled


def _frame(seq: int) -> bytes:
    return wire.encode_snapshot(seq, seq, seq / 1000, np.zeros((8, 3), np.float32),
                                displacement=True)  # fmt: skip


def test_a_stale_frame_is_replaced_by_a_fresh_snapshot_after_the_waiting_events():
    clock = FakeClock(0.0)
    client = Client(1, "w", "observer", RoomConfig(stale_frame_s=1.0, too_slow_s=3.0),
                    node_count=8, threshold=1e-6, clock=clock)  # fmt: skip
    head = _frame(1)
    client.send_frame(head)  # being written, perhaps: it stays
    client.send_text("event a")
    client.send_frame(_frame(2))
    client.send_text("event b")
    clock.now = 1.0
    assert not client.stale(clock.now)  # at the limit, not past it
    clock.now = 1.5
    assert client.stale(clock.now) and not client.too_slow(clock.now)
    fresh = _frame(3)
    client.refresh(fresh)
    assert list(client.outbox) == [head, "event a", "event b", fresh]
    assert not client.stale(clock.now)  # once: the snapshot's wait is the last
    clock.now = 1.5 + 3.0
    assert not client.too_slow(clock.now)  # too_slow_s counts from the snapshot
    clock.now = 1.5 + 3.1
    assert client.too_slow(clock.now)


def test_a_client_that_reads_its_snapshot_may_be_refreshed_again_later():
    clock = FakeClock(0.0)
    client = _client(stale_frame_s=1.0)
    client.clock = clock
    client.send_frame(_frame(1))
    clock.now = 2.0
    client.refresh(_frame(2))
    while (item := client.next_item()) is not None:
        client.written(item)
    assert not client.refreshed and not client.state_pending
    client.send_frame(_frame(3))
    clock.now = 3.5
    assert client.stale(clock.now)


def _figures(client: Client) -> tuple:
    return (list(client.outbox), dict(client._keyed), client.bytes_sent, client.frames_sent,
            client.state_waiting_since, client.refreshed)  # fmt: skip


def test_a_pass_written_at_once_counts_as_its_items_one_by_one():
    rng = np.random.default_rng(4)
    for trial in range(60):
        pair = [_client(), _client()]
        for client in pair:
            client.clock = lambda: 1.0
        for step in range(int(rng.integers(1, 12))):
            kind = int(rng.integers(0, 4))
            for client in pair:  # the same items (the same objects) into both
                if kind == 0:
                    client.send_frame(b"frame %d" % step)
                elif kind == 1:
                    client.send_text(f"force {step}", key="force")
                elif kind == 2:
                    client.send_text(f"pong {step} é")  # not ASCII: its bytes are counted
                else:
                    client.send_frame(b"welcome", state=False)
        if trial % 3 == 0:
            for client in pair:
                client.written(client.next_item())  # one went before, on its own
        taken = int(rng.integers(0, len(pair[0].outbox) + 1))
        one_by_one, at_once = pair
        items = list(at_once.outbox)[:taken]
        for item in list(one_by_one.outbox)[:taken]:
            one_by_one.written(item)
        at_once.written_all(items)
        assert _figures(at_once) == _figures(one_by_one)
