"""rooms.clients: keyed messages hold one place in a slow client's queue; per-kind limits."""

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
    assert client.allowed("release", 0.0) == "more than 1 grab requests per second"
    assert client.allowed("drag", 0.0) is None  # another kind's bucket
    assert client.allowed("grab", 1.0) is None  # refilled
