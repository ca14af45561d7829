"""The scripted client's shortcuts rest on what the server's encoder writes; it acks as the
browser does."""

import numpy as np

import wire
from loadtest import client


def test_observers_recognise_forces_messages_by_the_encoders_prefix():
    forces = wire.Forces(tick=7, forces=[wire.UserForce(user=3, force_n=(0.5, -1.0, 2.0))])
    assert wire.encode_control(forces).startswith(client._FORCES_PREFIX)
    others = [
        wire.Force(user=3, tick=7, force_n=(0.5, -1.0, 2.0)),
        wire.Stats(tick=1, time_s=0.0, tick_ms=0.1, physics_hz=1000.0, active_nodes=0,
                   bytes_out_per_s=0.0),
        wire.GrabEnded(user=3, reason="released", tick=7),
    ]  # fmt: skip
    assert not any(wire.encode_control(m).startswith(client._FORCES_PREFIX) for m in others)


async def test_observers_ack_at_most_every_watcher_interval_as_the_browser_does():
    observer = client.ScriptedClient("ws://127.0.0.1:1/ws", "r", "c", "o", clock0=0.0)
    sent = []

    async def send(message):
        sent.append(message.frame)

    observer.send = send
    clock = iter([0.0, 0.033, 0.066, 0.26, 0.29, 0.51])
    observer.now = lambda: next(clock)
    for frame_seq in range(1, 7):
        kind = "snapshot" if frame_seq == 1 else "delta"
        frame = _state_frame(kind, frame_seq)
        await observer.on_binary(frame)
    assert sent == [1, 4, 6]
    assert observer.counters.snapshots == 1 and observer.counters.deltas == 5


def _state_frame(kind: str, frame_seq: int) -> bytes:
    if kind == "snapshot":
        return wire.encode_snapshot(frame_seq, 0, 0.0, np.zeros((2, 3), np.float32))
    return wire.encode_delta(frame_seq, frame_seq - 1, 0, 0.0, np.array([1]),
                             np.zeros((1, 3), np.float32), node_total=2)  # fmt: skip


async def test_a_trainee_times_its_drags_from_the_header_and_its_nodes_entry_alone(monkeypatch):
    """The latency (first frame past the drag's pong) and the visible latency (first such frame
    carrying the contact node) without decoding any frame's positions."""

    def no_full_decode(data):
        raise AssertionError("a trainee decoded a whole frame")

    monkeypatch.setattr(wire, "decode_binary", no_full_decode)
    trainee = client.Trainee("ws://127.0.0.1:1/ws", "r", "c", "t", clock0=0.0,
                             script=client.Script(), rng=np.random.default_rng(0))  # fmt: skip
    acked = []

    async def send(message):
        acked.append(message.frame)

    trainee.send = send
    trainee.node = 5
    entry = [7, 1.0, None]  # ping 7, its drag sent at 1.0 s on the run clock
    trainee.pending.append(entry)
    trainee.by_ping[7] = entry
    trainee.on_message(wire.Pong(seq=7, time_s=1.0, server_time_s=0.500))
    clock = iter([1.02, 1.05, 1.09])
    trainee.now = lambda: next(clock)

    def delta(frame_seq: int, time_s: float, nodes: list[int]) -> bytes:
        return wire.encode_delta(frame_seq, frame_seq - 1, 0, time_s, np.array(nodes),
                                 np.zeros((len(nodes), 3), np.float32), node_total=10)  # fmt: skip

    await trainee.on_binary(delta(2, 0.500, [5]))  # not past the pong: reflects nothing
    await trainee.on_binary(delta(3, 0.533, [1, 2]))  # reflects the drag, not the node
    assert [(s.t_s, round(s.latency_s, 3), s.visible_s) for s in trainee.samples] == [
        (1.0, 0.05, None)
    ]
    await trainee.on_binary(delta(4, 0.566, [2, 5, 9]))  # carries the contact node
    assert round(trainee.samples[0].visible_s, 3) == 0.09 and not trainee.unseen
    assert acked == [2, 3, 4]
    assert trainee.counters.deltas == 3 and trainee.counters.delta_nodes == 6
