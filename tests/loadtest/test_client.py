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
